// The shipped configurations' outputs held against checked-in digests (tests/outputs/digests/<case>.txt), so that
// any change in a number, a format or a file of the output folder is seen, and explained in the commit that
// regenerates them (`cmake --build build --target update_output_digests`, or this program with
// SLVNAV_UPDATE_DIGESTS=1 in the environment).
//
// Each case runs the built `slvnav` on a file under config/ with --quiet into a temporary folder and digests every
// file there: FNV-1a, 64 bits, over the file's bytes. summary.json names absolute paths (the configuration file,
// the plugin libraries); they are replaced by <build> and <source> before hashing, so that the digests hold in any
// checkout, and every other byte counts.
#include "cli_support.hpp"

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iterator>
#include <map>
#include <ostream>
#include <sstream>
#include <string>
#include <vector>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

struct Case {
  const char* name;     ///< the test's name
  const char* digests;  ///< digest file tests/outputs/digests/<digests>.txt (cases may share one)
  const char* config;   ///< relative to the source tree
  const char* args;    ///< extra command-line options
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.name; }  // gtest's name of a failing case

/// FNV-1a 64: stable across platforms and builds, and enough to see any change of a byte (not a security hash).
std::uint64_t fnv1a64(const std::string& bytes) {
  std::uint64_t h = 14695981039346656037ull;
  for (const unsigned char c : bytes) {
    h ^= c;
    h *= 1099511628211ull;
  }
  return h;
}

std::string read_all(const fs::path& p) {
  std::ifstream in(p.string(), std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void replace_all(std::string& s, const std::string& from, const std::string& to) {
  if (from.empty()) return;
  for (std::size_t pos = s.find(from); pos != std::string::npos; pos = s.find(from, pos + to.size()))
    s.replace(pos, from.size(), to);
}

/// The checkout-dependent prefixes of summary.json, as written and as canonical paths (longest first: the build
/// folder may lie inside the source tree).
std::string normalised(std::string text) {
  boost::system::error_code ec;
  const std::vector<std::pair<std::string, std::string>> prefixes = {
      {fs::canonical(SLVNAV_BINARY_DIR, ec).string(), "<build>"},
      {std::string(SLVNAV_BINARY_DIR), "<build>"},
      {fs::canonical(SLVNAV_SOURCE_DIR, ec).string(), "<source>"},
      {std::string(SLVNAV_SOURCE_DIR), "<source>"}};
  for (const auto& p : prefixes) replace_all(text, p.first, p.second);
  return text;
}

/// relative path -> "digest size" of every file below `dir`, in path order.
std::map<std::string, std::string> digest_folder(const fs::path& dir) {
  std::map<std::string, std::string> out;
  for (fs::recursive_directory_iterator it(dir), end; it != end; ++it) {
    if (!fs::is_regular_file(it->path())) continue;
    const std::string rel = it->path().lexically_relative(dir).generic_string();
    std::string bytes = read_all(it->path());
    if (it->path().filename() == "summary.json") bytes = normalised(bytes);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%016llx %zu", static_cast<unsigned long long>(fnv1a64(bytes)), bytes.size());
    out[rel] = buf;
  }
  return out;
}

fs::path digest_file(const Case& c) { return fs::path(SLVNAV_SOURCE_DIR) / "tests/outputs/digests" / (std::string(c.digests) + ".txt"); }

std::string header(const Case& c) {
  return std::string("# slvnav compare ") + c.config + " (the options of each case: tests/outputs/test_output_digests.cpp)" +
         "\n# <FNV-1a 64 of the bytes, hex> <bytes> <file>; summary.json with its absolute paths as <build>, <source>\n"
         "# regenerate: cmake --build build --target update_output_digests (and say in the commit why numbers moved)\n";
}

std::map<std::string, std::string> read_digests(const fs::path& p) {
  std::map<std::string, std::string> out;
  std::ifstream in(p.string());
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string digest, size, file;
    ls >> digest >> size >> file;
    out[file] = digest + " " + size;
  }
  return out;
}

class OutputDigests : public ::testing::TestWithParam<Case> {};

TEST_P(OutputDigests, EveryFileMatchesItsCheckedInDigest) {
  const Case& c = GetParam();
  const fs::path out = fs::temp_directory_path() / fs::unique_path("slvnav-digest-%%%%%%%%");
  const testing::Outcome o = testing::run_slvnav(
      "", "compare " + (fs::path(SLVNAV_SOURCE_DIR) / c.config).string() + " " + c.args + " --quiet --out " + out.string());
  ASSERT_EQ(o.code, 0) << o.output;
  const std::map<std::string, std::string> got = digest_folder(out);
  fs::remove_all(out);
  ASSERT_FALSE(got.empty());
  if (const char* update = std::getenv("SLVNAV_UPDATE_DIGESTS"); update != nullptr && std::string(update) == "1") {
    // Cases that share a digest file must agree (e.g. --threads 1 and 2): the second may not overwrite the first.
    static std::map<std::string, std::map<std::string, std::string>> written;
    const auto [it, first] = written.emplace(c.digests, got);
    ASSERT_TRUE(first || it->second == got) << c.name << ": outputs differ from another case of " << digest_file(c);
    fs::create_directories(digest_file(c).parent_path());
    std::ofstream f(digest_file(c).string(), std::ios::trunc);
    f << header(c);
    for (const auto& kv : got) f << kv.second << ' ' << kv.first << '\n';
    ASSERT_TRUE(f.good()) << "cannot write " << digest_file(c);
    std::printf("wrote %s (%zu files)\n", digest_file(c).string().c_str(), got.size());
    return;
  }
  const std::map<std::string, std::string> want = read_digests(digest_file(c));
  ASSERT_FALSE(want.empty()) << digest_file(c) << " is missing or empty; generate it with the target update_output_digests";
  for (const auto& kv : want) {
    const auto it = got.find(kv.first);
    if (it == got.end()) ADD_FAILURE() << c.name << ": " << kv.first << " was not written";
    else EXPECT_EQ(it->second, kv.second) << c.name << ": " << kv.first << " differs from " << digest_file(c);
  }
  for (const auto& kv : got)
    if (want.count(kv.first) == 0) ADD_FAILURE() << c.name << ": " << kv.first << " is new (not in " << digest_file(c) << ")";
}

// Every shipped configuration under config/: the paper's five methods at one and two threads (the bytes may not
// depend on the thread count) and as a 3-seed Monte Carlo, the sweeps that include it, the consistent models'
// comparison and the EuRoC replays. config/paper/images.yaml runs its first 20 s (tests/outputs/data/images_20s.yaml,
// an include with duration_s overridden): the whole flight takes 26 s of CPU and 930 MiB; images_replay.yaml replays
// its shipped 1 s recording (tests/cross_light_image/data/images_1s). About 12 s of CPU in all.
INSTANTIATE_TEST_SUITE_P(
    Shipped, OutputDigests,
    ::testing::Values(
        Case{"paper_compare", "paper_compare", "config/paper/compare.yaml", "--threads 1"},
        Case{"paper_compare_threads2", "paper_compare", "config/paper/compare.yaml", "--threads 2"},
        Case{"paper_monte_carlo", "paper_monte_carlo", "config/paper/compare.yaml", "--seeds 3 --threads 2"},
        Case{"paper_sweep_beta", "paper_sweep_beta", "config/paper/sweep_beta.yaml", "--threads 2"},
        Case{"paper_literal_eq44", "paper_literal_eq44", "config/paper/literal_eq44.yaml", "--threads 2"},
        Case{"paper_images_20s", "paper_images_20s", "tests/outputs/data/images_20s.yaml", "--threads 2"},
        Case{"paper_images_replay", "paper_images_replay", "config/paper/images_replay.yaml", "--threads 2"},
        Case{"consistent_compare_all", "consistent_compare_all", "config/consistent/compare_all.yaml", "--threads 2"},
        Case{"euroc_v1_01_compare", "euroc_v1_01_compare", "config/euroc/v1_01_compare.yaml", "--threads 2"},
        Case{"euroc_v1_01_ins_only", "euroc_v1_01_ins_only", "config/euroc/v1_01_ins_only.yaml", "--threads 2"},
        Case{"euroc_v1_01_mocap_aided", "euroc_v1_01_mocap_aided", "config/euroc/v1_01_mocap_aided.yaml", "--threads 2"}),
    [](const ::testing::TestParamInfo<Case>& param_info) { return std::string(param_info.param.name); });

}  // namespace
}  // namespace slvnav::engine
