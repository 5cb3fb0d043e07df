// Every YAML example in every README of the repository validates with `slvnav validate` and this build's plugins.
//
// A ```yaml block must follow a marker line that says what the block is, so that no example escapes the check:
//   <!-- example: whole -->                       a whole configuration, validated as it is
//   <!-- example: top of FILE -->                 top-level keys deep-merged over FILE (an `include:`)
//   <!-- example: under A.B of FILE -->           keys placed under A.B of FILE (e.g. `methods.kf`, `scenario`)
// FILE is relative to the repository root. A marker may end with `; X -> Y` (before the `-->`): the text X of the
// block (a user's path, say) is replaced by the repository path Y, made absolute, before validation.
// The configuration is written beside the README (whole) or beside FILE, so that the relative paths of the example
// and of FILE resolve as a user's would; the file is removed afterwards.
#include <boost/filesystem.hpp>
#include "cli_support.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <fstream>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

struct Example {
  std::string readme;  ///< repository-relative
  int line = 0;        ///< of the ```yaml line
  std::string marker;  ///< the marker's text after "example:", "" when there is none
  std::string text;    ///< the block
};

std::vector<std::string> readmes() {
  std::vector<std::string> out;
  const fs::path root(SLVNAV_SOURCE_DIR);
  for (fs::recursive_directory_iterator it(root), end; it != end; ++it) {
    const std::string name = it->path().filename().string();
    if (fs::is_directory(it->path()) && (name.rfind("build", 0) == 0 || name[0] == '.')) {
      it.disable_recursion_pending();
      continue;
    }
    if (name == "README.md") out.push_back(fs::relative(it->path(), root).string());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::vector<Example> examples(const std::string& readme) {
  std::ifstream in(std::string(SLVNAV_SOURCE_DIR) + "/" + readme);
  std::vector<Example> out;
  std::string line, previous;
  int n = 0;
  const std::regex marker(R"(^<!-- example: (.*) -->\s*$)");
  while (std::getline(in, line)) {
    ++n;
    if (line.rfind("```yaml", 0) == 0) {
      Example e{readme, n, "", ""};
      std::smatch m;
      if (std::regex_match(previous, m, marker)) e.marker = m[1];
      while (std::getline(in, line) && line.rfind("```", 0) != 0) {
        ++n;
        e.text += line + "\n";
      }
      ++n;
      out.push_back(e);
    }
    previous = line;
  }
  return out;
}

/// The configuration to validate for `e` and where to write it; "" as path when the marker is not understood.
void configuration(const Example& e, std::string& path, std::string& yaml) {
  const std::string root = SLVNAV_SOURCE_DIR;
  std::string marker = e.marker, text = e.text;
  const std::size_t semi = marker.find("; ");
  if (semi != std::string::npos) {
    const std::string sub = marker.substr(semi + 2);
    marker.resize(semi);
    const std::size_t arrow = sub.find(" -> ");
    if (arrow == std::string::npos) return;
    const std::string from = sub.substr(0, arrow), to = root + "/" + sub.substr(arrow + 4);
    for (std::size_t at; (at = text.find(from)) != std::string::npos;) text.replace(at, from.size(), to);
  }
  const std::string tag = fs::unique_path(".readme-example-%%%%%%%%.yaml").string();
  std::smatch m;
  if (marker == "whole") {
    path = (fs::path(root) / e.readme).parent_path().string() + "/" + tag;
    yaml = text;
    return;
  }
  static const std::regex top(R"(^top of (\S+)$)"), under(R"(^under (\S+) of (\S+)$)");
  std::string file, keys;
  if (std::regex_match(marker, m, top)) {
    file = m[1];
  } else if (std::regex_match(marker, m, under)) {
    keys = m[1];
    file = m[2];
  } else {
    return;
  }
  if (!fs::exists(root + "/" + file)) return;
  path = (fs::path(root) / file).parent_path().string() + "/" + tag;
  std::ostringstream out;
  out << "include: " << fs::path(file).filename().string() << "\n";
  std::string indent;
  for (std::size_t start = 0; !keys.empty() && start <= keys.size();) {
    const std::size_t dot = std::min(keys.find('.', start), keys.size());
    out << indent << keys.substr(start, dot - start) << ":\n";
    indent += "  ";
    start = dot + 1;
  }
  std::istringstream lines(text);
  for (std::string l; std::getline(lines, l);) out << indent << l << "\n";
  yaml = out.str();
}

TEST(ReadmeExamples, EveryYamlExampleValidates) {
  std::size_t checked = 0;
  for (const std::string& readme : readmes()) {
    for (const Example& e : examples(readme)) {
      const std::string where = e.readme + ":" + std::to_string(e.line);
      ASSERT_FALSE(e.marker.empty()) << where << ": a ```yaml block without an '<!-- example: ... -->' line before it";
      std::string path, yaml;
      configuration(e, path, yaml);
      ASSERT_FALSE(path.empty()) << where << ": marker not understood (or its file does not exist): " << e.marker;
      std::ofstream(path) << yaml;
      const fs::path out = fs::temp_directory_path() / fs::unique_path("slvnav-readme-%%%%%%%%");
      const testing::Outcome o = testing::run_slvnav("", "validate " + path + " --out " + out.string());
      fs::remove(path);
      EXPECT_EQ(o.code, 0) << where << " (" << e.marker << ") does not validate:\n" << yaml << "\n" << o.output;
      ++checked;
    }
  }
  // The READMEs hold examples: a scan that finds none has lost its way (a moved tree, a changed fence).
  EXPECT_GE(checked, 6u);
}

TEST(ReadmeExamples, TheCheckCatchesABrokenExample) {
  // The same path as the real examples, on a block that names a type no plugin declares.
  const Example bad{"README.md", 1, "under methods.kf of config/paper/compare.yaml",
                    "filter: {type: kalman_filtre}\n"};
  std::string path, yaml;
  configuration(bad, path, yaml);
  ASSERT_FALSE(path.empty());
  std::ofstream(path) << yaml;
  const testing::Outcome o = testing::run_slvnav("", "validate " + path);
  fs::remove(path);
  EXPECT_EQ(o.code, 2) << o.output;
  EXPECT_NE(o.output.find("kalman_filtre"), std::string::npos) << o.output;
}

}  // namespace
}  // namespace slvnav::engine
