#include <slvnav/engine/config_tree.hpp>

#include <gtest/gtest.h>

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

}  // namespace
}  // namespace slvnav::engine
