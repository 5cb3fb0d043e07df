#include <slvnav/engine/config_tree.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <fstream>

namespace slvnav::engine {
namespace {

TEST(ConfigTree, MarksAreOneBasedLineAndColumn) {
  Diagnostics d;
  const ConfigNode root = parse_config_text("a: 1\nb:\n  c: [1, 2]\n", "x.yaml", d);
  ASSERT_TRUE(d.empty()) << d.str();
  const ConfigNode* c = root.find("b")->find("c");
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(c->mark.line, 3);
  EXPECT_EQ(c->mark.column, 6);
  EXPECT_EQ(root.find_entry("b")->key_mark.str(), "x.yaml:2:1");
}

TEST(ConfigTree, SyntaxErrorHasPosition) {
  Diagnostics d;
  parse_config_text("a: [1, 2\nb: 3\n", "bad.yaml", d);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d.str().find("bad.yaml:"), std::string::npos);
  EXPECT_NE(d.str().find("YAML syntax"), std::string::npos);
}

TEST(ConfigTree, DuplicateKeyIsAnError) {
  Diagnostics d;
  parse_config_text("a: 1\na: 2\n", "dup.yaml", d);
  ASSERT_EQ(d.size(), 1u);
  EXPECT_NE(d.str().find("dup.yaml:2:1: error: duplicate key 'a'"), std::string::npos) << d.str();
}

TEST(ConfigTree, MergeKeysAndDeepMerge) {
  Diagnostics d;
  const ConfigNode root = parse_config_text(
      "base: &b {x: 1, y: {p: 1, q: 2}}\nuse:\n  <<: *b\n  x: 5\n", "m.yaml", d);
  ASSERT_TRUE(d.empty()) << d.str();
  const ConfigNode* use = root.find("use");
  EXPECT_EQ(use->find("x")->scalar, "5");
  EXPECT_EQ(use->find("y")->find("q")->scalar, "2");

  const ConfigNode a = parse_config_text("m: {p: {a: 1, b: 2}, l: [1, 2]}", "a", d);
  const ConfigNode b = parse_config_text("m: {p: {b: 3}, l: [9]}", "b", d);
  const ConfigNode m = merge_config(a, b);
  EXPECT_EQ(m.find("m")->find("p")->find("a")->scalar, "1");
  EXPECT_EQ(m.find("m")->find("p")->find("b")->scalar, "3");
  EXPECT_EQ(m.find("m")->find("l")->items.size(), 1u);
  EXPECT_EQ(m.find("m")->find("p")->find("b")->mark.file->c_str(), std::string("b"));
}

TEST(ConfigTree, CanonicalTextIsOrderSensitiveAndStable) {
  Diagnostics d;
  const ConfigNode a = parse_config_text("x: 1\ny: [a, b]\n", "a", d);
  const ConfigNode b = parse_config_text("x: 1\ny: [a, b]   # comment\n", "b", d);
  const ConfigNode c = parse_config_text("x: 2\ny: [a, b]\n", "c", d);
  EXPECT_EQ(canonical_text(a), canonical_text(b));
  EXPECT_NE(canonical_text(a), canonical_text(c));
}

// An alias inside its own anchor: yaml-cpp builds a node that contains itself, whose conversion recursed until
// the stack overflowed (SIGSEGV). Refused at the alias, naming the anchor's place.
TEST(ConfigTree, AliasInsideItsOwnAnchorIsRefusedAtTheAlias) {
  Diagnostics d;
  const ConfigNode root = parse_config_text("definitions: &x [*x]\n", "self.yaml", d);
  ASSERT_EQ(d.size(), 1u) << d.str();
  EXPECT_EQ(d.items()[0].str(), "self.yaml:1:18: error: the alias '*x' is inside the anchor '&x' it refers to "
                                "(self.yaml:1:14): a value that contains itself has no end");
  EXPECT_TRUE(root.is_null());
  Diagnostics m;
  parse_config_text("a: 1\nb: &m {c: [1, {d: *m}]}\n", "map.yaml", m);
  ASSERT_EQ(m.size(), 1u) << m.str();
  EXPECT_NE(m.str().find("map.yaml:2:19: error: the alias '*m' is inside the anchor '&m'"), std::string::npos)
      << m.str();
}

// Aliases of complete anchors are copies, as before: counted, not refused.
TEST(ConfigTree, AliasesOfCompleteAnchorsAreCopied) {
  Diagnostics d;
  const ConfigNode root = parse_config_text("a: &v [1, 2]\nb: [*v, *v]\n", "ok.yaml", d);
  ASSERT_TRUE(d.empty()) << d.str();
  ASSERT_EQ(root.find("b")->items.size(), 2u);
  EXPECT_EQ(root.find("b")->items[1].items[1].scalar, "2");
}

/// Ten anchors of nine aliases each (0.6 KB): 9^10 values once expanded.
std::string alias_bomb() {
  std::string text = "definitions:\n  a0: &a0 [x, x, x, x, x, x, x, x, x]\n";
  for (int i = 1; i < 10; ++i) {
    text += "  a" + std::to_string(i) + ": &a" + std::to_string(i) + " [";
    for (int k = 0; k < 9; ++k) text += (k ? ", *a" : "*a") + std::to_string(i - 1);
    text += "]\n";
  }
  return text;
}

// It took 77 s and 4 GB before bad_alloc; now refused from the events alone, at the alias that crosses the limit.
TEST(ConfigTree, AliasBombIsRefusedBeforeExpansion) {
  Diagnostics d;
  const ConfigNode root = parse_config_text(alias_bomb(), "bomb.yaml", d);
  ASSERT_EQ(d.size(), 1u) << d.str();
  EXPECT_NE(d.str().find("bomb.yaml:8:12: error: the configuration expands to more than 1000000 values with the "
                         "alias '*a5'"),
            std::string::npos)
      << d.str();
  EXPECT_TRUE(root.is_null());
}

// The count is of the expanded tree: the mapping, its key and value, and each alias's whole anchor.
TEST(ConfigTree, NodeLimitCountsExpandedValuesExactly) {
  const std::string text = "a: &v [1, 2]\nb: *v\n";  // map, a, [ ], 1, 2, b, and *v's three again: 9
  ConfigLimits limits;
  limits.max_nodes = 9;
  Diagnostics ok;
  parse_config_text(text, "n.yaml", ok, limits);
  EXPECT_TRUE(ok.empty()) << ok.str();
  limits.max_nodes = 8;
  Diagnostics over;
  parse_config_text(text, "n.yaml", over, limits);
  EXPECT_NE(over.str().find("n.yaml:2:4: error: the configuration expands to more than 8 values with the alias '*v'"),
            std::string::npos)
      << over.str();
}

// A file and its includes share one budget: two files of 5 values each pass 10 and fail 9.
TEST(ConfigTree, IncludesShareTheNodeLimit) {
  namespace fs = boost::filesystem;
  const fs::path dir = fs::temp_directory_path() / fs::unique_path("slvnav-limits-%%%%%%");
  fs::create_directories(dir);
  std::ofstream((dir / "base.yaml").string()) << "x: 1\ny: 2\n";          // map, x, 1, y, 2
  std::ofstream((dir / "top.yaml").string()) << "include: base.yaml\n";    // map, include, base.yaml
  ConfigLimits limits;
  limits.max_nodes = 8;
  Diagnostics ok;
  load_config_file((dir / "top.yaml").string(), ok, limits);
  EXPECT_TRUE(ok.empty()) << ok.str();
  limits.max_nodes = 7;
  Diagnostics over;
  load_config_file((dir / "top.yaml").string(), over, limits);
  EXPECT_NE(over.str().find("base.yaml:2:4: error: the configuration expands to more than 7 values"),
            std::string::npos)
      << over.str();
  fs::remove_all(dir);
}

// The file size limit, read no further than one byte past it (so /dev/zero costs the limit, not the memory).
TEST(ConfigTree, FileSizeLimitNamesTheFile) {
  namespace fs = boost::filesystem;
  const fs::path file = fs::temp_directory_path() / fs::unique_path("slvnav-size-%%%%%%.yaml");
  std::ofstream(file.string()) << "a: 12345\n";  // 9 bytes
  ConfigLimits limits;
  limits.max_file_bytes = 9;
  Diagnostics ok;
  EXPECT_EQ(load_config_file(file.string(), ok, limits).find("a")->scalar, "12345");
  EXPECT_TRUE(ok.empty()) << ok.str();
  limits.max_file_bytes = 8;
  Diagnostics over;
  load_config_file(file.string(), over, limits);
  EXPECT_EQ(over.str(), file.string() + ": error: the file is larger than 8 bytes, the limit for a configuration "
                                        "file (SLVNAV_MAX_YAML_BYTES)\n");
  Diagnostics zero;
  load_config_file("/dev/zero", zero, limits);
  EXPECT_NE(zero.str().find("/dev/zero: error: the file is larger than 8 bytes"), std::string::npos) << zero.str();
  fs::remove(file);
}

TEST(ConfigTree, LimitsFromTheEnvironment) {
  ::setenv("SLVNAV_MAX_YAML_NODES", "123", 1);
  ::setenv("SLVNAV_MAX_YAML_BYTES", "4567", 1);
  const ConfigLimits l = config_limits_from_environment();
  EXPECT_EQ(l.max_nodes, 123u);
  EXPECT_EQ(l.max_file_bytes, 4567u);
  for (const char* bad : {"0", "-5", "12x", "99999999999999999999999"}) {
    ::setenv("SLVNAV_MAX_YAML_NODES", bad, 1);
    try {
      config_limits_from_environment();
      ADD_FAILURE() << bad << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(e.diagnostics().str().find("SLVNAV_MAX_YAML_NODES: error: '" + std::string(bad) +
                                           "' is not a whole number of at least 1"),
                std::string::npos)
          << e.diagnostics().str();
    }
  }
  ::unsetenv("SLVNAV_MAX_YAML_NODES");
  ::unsetenv("SLVNAV_MAX_YAML_BYTES");
  const ConfigLimits d = config_limits_from_environment();
  EXPECT_EQ(d.max_nodes, 1000000u);
  EXPECT_EQ(d.max_file_bytes, 16u << 20);
}

}  // namespace
}  // namespace slvnav::engine
