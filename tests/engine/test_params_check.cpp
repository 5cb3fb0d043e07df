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

}  // namespace
}  // namespace slvnav::engine
