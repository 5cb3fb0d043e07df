#include <slvnav/engine/params_check.hpp>
#include <slvnav/nav_math.hpp>

#include <gtest/gtest.h>

namespace slvnav::engine {
namespace {

const ParamSpec kSpecs[] = {
    {"gyro_bias", ParamType::kReal, "deg_h", "1", 0, 100, 0, nullptr, "bias"},
    {"beta", ParamType::kReal, "", "0.1", 0, 1, 0, nullptr, "forgetting factor"},
    {"sigmas", ParamType::kRealVector, "mm", "[3, 3, 7]", 0, kNoMax, 3, nullptr, ""},
    {"mode", ParamType::kChoice, "", "robust", 0, 0, 0, "robust|paper", ""},
    {"count", ParamType::kInt, "", "3", 1, 10, 0, nullptr, ""},
    {"flag", ParamType::kBool, "", "true", 0, 0, 0, nullptr, ""},
    {"needed", ParamType::kString, "", nullptr, 0, 0, 0, nullptr, ""},
};

Params check(const std::string& yaml, Diagnostics& d) {
  static ConfigNode keep;
  keep = parse_config_text(yaml, "p.yaml", d);
  return check_params(&keep, keep.mark, "demo", kSpecs, std::size(kSpecs), "", d);
}

TEST(ParamsCheck, ConvertsUnitsOnceToSi) {
  Diagnostics d;
  const Params p = check("gyro_bias_deg_h: 36\nsigmas_mm: [1, 2, 3]\nneeded: x\n", d);
  ASSERT_TRUE(d.empty()) << d.str();
  EXPECT_DOUBLE_EQ(p.real("gyro_bias"), 36.0 * kDegToRad / 3600.0);
  EXPECT_DOUBLE_EQ(p.reals("sigmas")[2], 3e-3);
  EXPECT_DOUBLE_EQ(p.real("beta"), 0.1);  // default
  EXPECT_EQ(p.text("mode"), "robust");
  EXPECT_EQ(p.integer("count"), 3);
  EXPECT_TRUE(p.boolean("flag"));
}

TEST(ParamsCheck, UnitTable) {
  double f;
  ASSERT_TRUE(unit_to_si("deg_sqrt_h", f));
  EXPECT_DOUBLE_EQ(f, kDegToRad / 60.0);
  ASSERT_TRUE(unit_to_si("mg", f));
  EXPECT_DOUBLE_EQ(f, 9.80665e-3);
  EXPECT_FALSE(unit_to_si("furlong", f));
}

TEST(ParamsCheck, ReportsEveryProblemWithItsLine) {
  Diagnostics d;
  check("beta: 1.3\nsigmas_mm: [1, 2]\nmode: robst\ncount: 2.5\nflag: maybe\ngyro_bias_deg_s: 1\nbta: 2\n", d);
  const std::string s = d.str();
  EXPECT_NE(s.find("p.yaml:1:7: error: beta = 1.3; violated constraint: 0 <= beta <= 1"), std::string::npos) << s;
  EXPECT_NE(s.find("p.yaml:2:12: error: sigmas_mm: expected 3 numbers, found 2"), std::string::npos) << s;
  EXPECT_NE(s.find("'robst' is not one of robust, paper; did you mean 'robust'?"), std::string::npos) << s;
  EXPECT_NE(s.find("count: expected an integer, found '2.5'"), std::string::npos) << s;
  EXPECT_NE(s.find("flag: expected true or false, found 'maybe'"), std::string::npos) << s;
  EXPECT_NE(s.find("unknown parameter 'gyro_bias_deg_s' for type 'demo'; 'gyro_bias' is given in deg_h: write gyro_bias_deg_h"),
            std::string::npos) << s;
  EXPECT_NE(s.find("unknown parameter 'bta' for type 'demo'; did you mean 'beta'?"), std::string::npos) << s;
  EXPECT_NE(s.find("missing required parameter 'needed' of type 'demo'"), std::string::npos) << s;
  EXPECT_EQ(d.size(), 8u) << s;
}

TEST(ParamsCheck, VectorElementRangeAndType) {
  Diagnostics d;
  check("needed: x\nsigmas_mm: [1, -2, a]\n", d);
  EXPECT_NE(d.str().find("sigmas_mm[1] = -2; violated constraint: sigmas_mm[1] >= 0"), std::string::npos) << d.str();
  EXPECT_NE(d.str().find("sigmas_mm[2]: expected a number"), std::string::npos) << d.str();
}

// --- The contract's declarations beyond inclusive ranges: exclusive bounds, rules, typed choices ---------------

enum class Mode { kRobust, kPaper };
constexpr const char* kModeChoices = "robust|paper";
static_assert(choice_index(kModeChoices, "robust") == static_cast<int>(Mode::kRobust));
static_assert(choice_index(kModeChoices, "paper") == static_cast<int>(Mode::kPaper));
static_assert(choice_index(kModeChoices, "pape") == -1 && choice_index(kModeChoices, "paperx") == -1);
static_assert(choice_index("a|bb|c", "c") == 2 && choice_index("a|bb|c", "b") == -1 && choice_index("x", "x") == 0);

const ParamSpec kContract[] = {
    {"rate", ParamType::kReal, "hz", "10", 0, 1000, 0, nullptr, "", kMinExclusive | kMaxExclusive},
    {"low", ParamType::kReal, "", "1", 0, kNoMax, 0, nullptr, "", 0, "<= high"},
    {"high", ParamType::kReal, "", "2", 0, kNoMax, 0, nullptr, ""},
    {"floor", ParamType::kRealVector, "mm", "[1, 1, 1]", 0, kNoMax, 3, nullptr, "", 0, "< ceiling"},
    {"ceiling", ParamType::kRealVector, "m", "[0.002, 0.002, 0.002]", 0, kNoMax, 3, nullptr, ""},
    {"mode", ParamType::kChoice, "", "robust", 0, 0, 0, kModeChoices, ""},
    {"coupled", ParamType::kBool, "", "false", 0, 0, 0, nullptr, "", 0, "when true: mode = robust"},
};

Params check_contract(const std::string& yaml, Diagnostics& d) {
  static ConfigNode keep;
  keep = parse_config_text(yaml, "c.yaml", d);
  return check_params(&keep, keep.mark, "demo", kContract, std::size(kContract), "", d);
}

TEST(ParamsContract, ExclusiveBoundsRefuseTheBoundItself) {
  for (const char* bad : {"rate_hz: 0", "rate_hz: 1000", "rate_hz: -1"}) {
    Diagnostics d;
    check_contract(bad, d);
    EXPECT_NE(d.str().find("violated constraint: 0 < rate_hz < 1000"), std::string::npos) << bad << ": " << d.str();
  }
  Diagnostics d;
  const Params p = check_contract("rate_hz: 1e-9", d);
  EXPECT_TRUE(d.empty()) << d.str();
  EXPECT_DOUBLE_EQ(p.real("rate"), 1e-9);
  EXPECT_NE(describe_param(kContract[0]).find("0 < value < 1000"), std::string::npos) << describe_param(kContract[0]);
}

TEST(ParamsContract, ComparisonRulesNameBothKeysAtTheFirstOnesLine) {
  Diagnostics d;
  check_contract("mode: robust\nlow: 3\nhigh: 2\n", d);
  EXPECT_NE(d.str().find("c.yaml:2:6: error: low = 3 and high = 2; violated constraint: low <= high"),
            std::string::npos)
      << d.str();
  EXPECT_EQ(d.size(), 1u) << d.str();
  Diagnostics equal;
  check_contract("low: 2\nhigh: 2", equal);
  EXPECT_TRUE(equal.empty()) << equal.str();
  EXPECT_NE(describe_param(kContract[1]).find("<= high"), std::string::npos) << describe_param(kContract[1]);
}

TEST(ParamsContract, VectorRulesCompareElementWiseInSi) {
  // floor is in mm, ceiling in m: 2 mm < 0.002 m fails element 1 (equal), 1.9 mm < 0.002 m passes.
  Diagnostics d;
  check_contract("floor_mm: [1, 2, 1]", d);
  EXPECT_NE(d.str().find("floor_mm[1] = 2 and ceiling_m[1] = 0.002; violated constraint: floor_mm < ceiling_m"),
            std::string::npos)
      << d.str();
  Diagnostics ok;
  check_contract("floor_mm: [1.9, 1.9, 1.9]", ok);
  EXPECT_TRUE(ok.empty()) << ok.str();
}

TEST(ParamsContract, WhenRulesTieAWordToAnotherParameter) {
  Diagnostics d;
  check_contract("coupled: true\nmode: paper", d);
  EXPECT_NE(d.str().find("c.yaml:1:10: error: coupled = true needs mode = robust (found paper)"), std::string::npos)
      << d.str();
  for (const char* fine : {"coupled: true\nmode: robust", "coupled: false\nmode: paper"}) {
    Diagnostics f;
    check_contract(fine, f);
    EXPECT_TRUE(f.empty()) << fine << ": " << f.str();
  }
}

TEST(ParamsContract, ChoicesArriveTypedAndAsTheirWord) {
  Diagnostics d;
  const Params p = check_contract("mode: paper", d);
  ASSERT_TRUE(d.empty()) << d.str();
  EXPECT_EQ(p.choice<Mode>("mode"), Mode::kPaper);
  EXPECT_EQ(p.text("mode"), "paper");
  const Params q = check_contract("", d);
  EXPECT_EQ(q.choice<Mode>("mode"), Mode::kRobust);  // the default, typed too
}

TEST(ParamsContract, ABrokenRuleIsThePluginsFaultAndSaysSo) {
  const ParamSpec bad[] = {
      {"a", ParamType::kReal, "", "1", kNoMin, kNoMax, 0, nullptr, "", 0, "<= nothing"},
      {"b", ParamType::kReal, "", "1", kNoMin, kNoMax, 0, nullptr, "", 0, "about b"},
  };
  ConfigNode none;
  Diagnostics d;
  check_params(&none, none.mark, "broken", bad, std::size(bad), "", d);
  EXPECT_NE(d.str().find("plugin type 'broken' declares an invalid rule for a: '<= nothing'"), std::string::npos)
      << d.str();
  EXPECT_NE(d.str().find("plugin type 'broken' declares an invalid rule for b: 'about b'"), std::string::npos)
      << d.str();
}

}  // namespace
}  // namespace slvnav::engine
