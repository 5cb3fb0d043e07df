// Loading only the plugin libraries a file uses (plugin_registry.hpp): the index written beside the plugins, and
// the whole-folder fallback when it is missing or stale. On a copy of this build's plugin folder.
#include "test_support.hpp"

#include "cli_support.hpp"

#include <slvnav/engine/errors.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <algorithm>

#include <fstream>
#include <map>
#include <set>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

class PluginIndex : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / fs::unique_path("slvnav-index-%%%%%%%%");
    fs::create_directories(dir_);
    for (fs::directory_iterator it(fs::path(SLVNAV_BINARY_DIR) / "plugins"), end; it != end; ++it)
      if (it->path().extension() == ".so") fs::copy_file(it->path(), dir_ / it->path().filename());
    PluginRegistry all = registry();
    all.load();
    ASSERT_TRUE(all.errors().empty()) << all.errors().front();
    n_libraries_ = all.libraries().size();
    if (n_libraries_ < 2) GTEST_SKIP() << "needs at least two plugin libraries in " << SLVNAV_BINARY_DIR << "/plugins";
    // A type of the last library (in load order), and every type name by role, to compare against.
    for (const PluginType* t : all.types()) {
      if (t->library == all.libraries().back()) wanted_ = t->type_name, wanted_library_ = t->library->path;
      all_names_.insert(t->type_name);
      library_of_[t->type_name] = t->library->path;
    }
  }
  void TearDown() override { fs::remove_all(dir_); }

  PluginRegistry registry() const {
    PluginRegistry r;
    r.add_search_path(dir_.string());
    return r;
  }
  static std::set<std::string> names(const PluginRegistry& r) {
    std::set<std::string> out;
    for (Role role : {Role::kSource, Role::kPropagator, Role::kFilter, Role::kMeasurementModel})
      for (const auto& n : r.type_names(role)) out.insert(n);
    return out;
  }

  fs::path dir_;
  std::size_t n_libraries_ = 0;
  std::string wanted_, wanted_library_;
  std::set<std::string> all_names_;
  std::map<std::string, std::string> library_of_;
};

TEST_F(PluginIndex, WithoutAnIndexEveryLibraryLoads) {
  PluginRegistry r = registry();
  r.load_for({wanted_});
  EXPECT_TRUE(r.errors().empty());
  EXPECT_EQ(r.libraries().size(), n_libraries_);
}

TEST_F(PluginIndex, ACurrentIndexLoadsOnlyTheLibrariesOfTheWantedTypes) {
  write_plugin_index(dir_.string());
  ASSERT_TRUE(fs::exists(dir_ / kPluginIndexFile));
  PluginRegistry r = registry();
  r.load_for({wanted_, "not_a_type", "42"});
  EXPECT_TRUE(r.errors().empty()) << r.errors().front();
  ASSERT_EQ(r.libraries().size(), 1u);
  EXPECT_EQ(r.libraries().front()->path, wanted_library_);
  ASSERT_NE(r.find(wanted_), nullptr);
  // The others are known without being loaded: every type name (for error messages), every library (summary.json).
  EXPECT_EQ(names(r), all_names_);
  ASSERT_EQ(r.known_libraries().size(), n_libraries_);
  std::size_t loaded = 0;
  for (const auto& k : r.known_libraries()) loaded += k.loaded ? 1 : 0;
  EXPECT_EQ(loaded, 1u);
  // Nothing wanted: nothing loaded. load() (`slvnav plugins`) still loads them all.
  PluginRegistry none = registry();
  none.load_for({});
  EXPECT_TRUE(none.libraries().empty());
  PluginRegistry all = registry();
  all.load();
  EXPECT_EQ(all.libraries().size(), n_libraries_);
}

TEST_F(PluginIndex, KnownLibrariesAreInTheOrderAWholeLoadFindsThem) {
  PluginRegistry whole = registry();
  whole.load();
  write_plugin_index(dir_.string());
  PluginRegistry r = registry();
  r.load_for({wanted_});
  ASSERT_EQ(r.known_libraries().size(), whole.known_libraries().size());
  for (std::size_t i = 0; i < whole.known_libraries().size(); ++i) {
    EXPECT_EQ(r.known_libraries()[i].path, whole.known_libraries()[i].path);
    EXPECT_EQ(r.known_libraries()[i].name, whole.known_libraries()[i].name);
    EXPECT_EQ(r.known_libraries()[i].version, whole.known_libraries()[i].version);
  }
}

TEST_F(PluginIndex, AStaleIndexLoadsTheWholeFolder) {
  write_plugin_index(dir_.string());
  // A rebuilt library: another modification time.
  const fs::path lib = wanted_library_;
  fs::last_write_time(lib, fs::last_write_time(lib) + 10);
  PluginRegistry rebuilt = registry();
  rebuilt.load_for({wanted_});
  EXPECT_EQ(rebuilt.libraries().size(), n_libraries_);

  write_plugin_index(dir_.string());
  // A library added to the folder after the index was written: here one that does not load, which must be reported.
  { std::ofstream(dir_ / "zz_added.so") << "not a library\n"; }
  PluginRegistry added = registry();
  added.load_for({wanted_});
  EXPECT_EQ(added.libraries().size(), n_libraries_);
  ASSERT_EQ(added.errors().size(), 1u);
  EXPECT_NE(added.errors().front().find("zz_added.so: cannot be loaded as a shared library"), std::string::npos);
  fs::remove(dir_ / "zz_added.so");

  // A removed library.
  write_plugin_index(dir_.string());
  fs::remove(lib);
  PluginRegistry removed = registry();
  removed.load_for({wanted_});
  EXPECT_EQ(removed.libraries().size(), n_libraries_ - 1);
}

TEST_F(PluginIndex, AnIndexOfAnotherFormatOrEngineIsIgnored) {
  for (const char* text : {"", "slvnav-plugin-index\t99\n", "slvnav-plugin-index\t1\nengine\t0\tother\n",
                           "garbage\n"}) {
    { std::ofstream(dir_ / kPluginIndexFile) << text; }
    PluginRegistry r = registry();
    r.load_for({wanted_});
    EXPECT_EQ(r.libraries().size(), n_libraries_) << text;
    EXPECT_TRUE(r.errors().empty()) << text;
  }
}

TEST_F(PluginIndex, ADuplicateTypeIsAnErrorEvenWhenItsLibraryIsNotLoaded) {
  write_plugin_index(dir_.string());
  // A second folder offering the same types (a copy of the wanted library), after the indexed one.
  const fs::path second = dir_ / "second";
  fs::create_directories(second);
  fs::copy_file(wanted_library_, second / "copy.so");
  PluginRegistry r = registry();
  r.add_search_path(second.string());
  std::string other;
  for (const auto& n : all_names_)
    if (library_of_[n] != wanted_library_) other = n;
  r.load_for({other});  // the wanted library's types stay unloaded in the indexed folder
  bool reported = false;
  for (const auto& e : r.errors()) reported = reported || e.find("is already registered by") != std::string::npos;
  EXPECT_TRUE(reported);
}

TEST_F(PluginIndex, WritingRefusesAFolderWithABrokenLibrary) {
  { std::ofstream(dir_ / "broken.so") << "not a library\n"; }
  EXPECT_THROW(write_plugin_index(dir_.string()), PluginLoadError);
  EXPECT_FALSE(fs::exists(dir_ / kPluginIndexFile));
  EXPECT_THROW(write_plugin_index((dir_ / "missing").string()), RuntimeError);
}

TEST_F(PluginIndex, TheProgramWritesTheIndexAndStillListsEveryType) {
  const testing::Outcome w = testing::run_slvnav("", "plugins --write-index " + dir_.string());
  ASSERT_EQ(w.code, 0) << w.output;
  EXPECT_TRUE(fs::exists(dir_ / kPluginIndexFile));
  // `slvnav plugins` loads every library, indexed or not: every type with its parameters. (On the program's own
  // folder, which the build indexes: a copy beside it would offer every type twice.)
  EXPECT_TRUE(fs::exists(fs::path(SLVNAV_BINARY_DIR) / "plugins" / kPluginIndexFile));
  const testing::Outcome list = testing::run_slvnav("SLVNAV_PLUGIN_PATH=", "plugins --all");
  EXPECT_EQ(list.code, 0) << list.output;
  for (const auto& n : all_names_) EXPECT_NE(list.output.find("\n" + n + " ("), std::string::npos) << n;
  // The short list: every type on one line of its own, and no parameter.
  const testing::Outcome brief = testing::run_slvnav("SLVNAV_PLUGIN_PATH=", "plugins");
  EXPECT_EQ(brief.code, 0) << brief.output;
  for (const auto& n : all_names_) EXPECT_NE(brief.output.find("\n  " + n + " "), std::string::npos) << n;
  EXPECT_EQ(brief.output.find("_deg_h"), std::string::npos) << brief.output;
  EXPECT_LT(std::count(brief.output.begin(), brief.output.end(), '\n'), 3 * static_cast<long>(all_names_.size()))
      << brief.output;
  EXPECT_EQ(testing::run_slvnav("", "plugins imu_csv --all").code, 2);
  EXPECT_EQ(testing::run_slvnav("", "plugins some_type --write-index " + dir_.string()).code, 2);
  { std::ofstream(dir_ / "broken.so") << "not a library\n"; }
  const testing::Outcome broken = testing::run_slvnav("", "plugins --write-index " + dir_.string());
  EXPECT_EQ(broken.code, 3) << broken.output;
  EXPECT_NE(broken.output.find("broken.so: cannot be loaded as a shared library"), std::string::npos) << broken.output;
}

}  // namespace
}  // namespace slvnav::engine
