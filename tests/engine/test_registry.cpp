// Plugin loading: every refusal is tested with a deliberately broken library.
#include "test_support.hpp"

#include <slvnav/engine/errors.hpp>

#include <gtest/gtest.h>

namespace slvnav::engine {
namespace {

using testing::plugin_dir;

std::string load_errors(const std::vector<std::string>& dirs, PluginRegistry* out = nullptr) {
  PluginRegistry r;
  for (const auto& d : dirs) r.add_search_path(d);
  r.load();
  std::string all;
  for (const auto& e : r.errors()) all += e + "\n";
  if (out) *out = std::move(r);
  return all;
}

TEST(Registry, LoadsTheTestPluginsAndTheirManifest) {
  PluginRegistry r;
  EXPECT_EQ(load_errors({plugin_dir("good")}, &r), "");
  const PluginType* t = r.find("test_truth");
  ASSERT_NE(t, nullptr);
  EXPECT_EQ(t->role, Role::kSource);
  EXPECT_EQ(t->library->name, "slvnav_test_plugins");
  EXPECT_EQ(t->library->version, "0.0.1");
  ASSERT_EQ(t->output_count(), 1u);
  EXPECT_STREQ(t->output(0).name, "truth");
  EXPECT_EQ(r.type_names(Role::kFilter), std::vector<std::string>{"test_kf"});
}

TEST(Registry, RefusesAnotherAbiVersionNamingBothValues) {
  const std::string e = load_errors({plugin_dir("wrong_abi")});
  EXPECT_NE(e.find("broken_wrong_abi.so: built against slvnav SDK ABI 999"), std::string::npos) << e;
  EXPECT_NE(e.find("this engine uses ABI " + std::to_string(SLVNAV_ABI_VERSION)), std::string::npos) << e;
  EXPECT_NE(e.find("fix: rebuild the plugin"), std::string::npos) << e;
}

TEST(Registry, RefusesAnotherStructSizeNamingTheStructAndBothSizes) {
  PluginRegistry r;
  const std::string e = load_errors({plugin_dir("struct_size")}, &r);
  EXPECT_NE(e.find("broken_struct_size.so: built against an SDK whose struct layouts differ from this engine's"),
            std::string::npos) << e;
  EXPECT_NE(e.find("struct ParamSpec is " + std::to_string(sizeof(ParamSpec) + 8) + " bytes in the plugin, " +
                   std::to_string(sizeof(ParamSpec)) + " bytes in this engine"),
            std::string::npos) << e;
  EXPECT_EQ(e.find("struct Entry"), std::string::npos) << e;  // only the struct that differs is named
  EXPECT_NE(e.find("fix: rebuild the plugin"), std::string::npos) << e;
  EXPECT_EQ(r.find("struct_size_source"), nullptr);  // refused before its entries were read
}

TEST(Registry, RefusesDebugContainersThatTheFingerprintCannotSee) {
#if !defined(__GLIBCXX__)
  GTEST_SKIP() << "_GLIBCXX_DEBUG changes layouts only with libstdc++";
#endif
  const std::string e = load_errors({plugin_dir("debug_containers")});
  EXPECT_NE(e.find("broken_debug_containers.so: built against an SDK whose struct layouts differ"), std::string::npos)
      << e;
  // std::map (Params) and std::vector (GrayImage) have other layouts; the sample structs without containers do not.
  EXPECT_NE(e.find("struct Params is "), std::string::npos) << e;
  EXPECT_NE(e.find("struct GrayImage is "), std::string::npos) << e;
  EXPECT_NE(e.find(std::to_string(sizeof(Params)) + " bytes in this engine"), std::string::npos) << e;
  EXPECT_EQ(e.find("struct ImuSample"), std::string::npos) << e;
}

TEST(Registry, RefusesAnotherBuildFingerprint) {
  const std::string e = load_errors({plugin_dir("bad_fingerprint")});
  EXPECT_NE(e.find("build fingerprint 'gcc-itanium eigen=3.3.7 novec' differs from the engine's"), std::string::npos) << e;
}

TEST(Registry, RefusesALibraryWithoutManifest) {
  const std::string e = load_errors({plugin_dir("not_a_plugin")});
  EXPECT_NE(e.find("broken_not_a_plugin.so: not a slvnav plugin"), std::string::npos) << e;
}

TEST(Registry, RefusesAFileThatIsNotALibrary) {
  const std::string e = load_errors({plugin_dir("garbage")});
  EXPECT_NE(e.find("garbage.so: cannot be loaded as a shared library"), std::string::npos) << e;
}

TEST(Registry, RefusesADuplicateTypeNamingBothFiles) {
  PluginRegistry r;
  const std::string e = load_errors({plugin_dir("good"), plugin_dir("duplicate_type")}, &r);
  EXPECT_NE(e.find("broken_duplicate_type.so: type 'test_truth' is already registered by"), std::string::npos) << e;
  EXPECT_NE(e.find("slvnav_test_plugins.so"), std::string::npos) << e;
  EXPECT_THROW(r.throw_if_errors(), PluginLoadError);
}

// The same type twice in one manifest was accepted (the second entry silently ignored by find()).
TEST(Registry, RefusesATypeRegisteredTwiceByOneLibrary) {
  PluginRegistry r;
  const std::string e = load_errors({plugin_dir("twice_in_library")}, &r);
  EXPECT_NE(e.find("broken_twice_in_library.so: type 'twice_source' is registered twice by this library (manifest "
                   "entries 0 and 1)"),
            std::string::npos)
      << e;
  EXPECT_EQ(r.find("twice_source"), nullptr);  // the library is refused as a whole
  EXPECT_THROW(r.throw_if_errors(), PluginLoadError);
}

// A null parameter name ended the program later with "basic_string: construction from null" (exit 1).
TEST(Registry, RefusesAParameterWithoutAName) {
  PluginRegistry r;
  const std::string e = load_errors({plugin_dir("null_param_name")}, &r);
  EXPECT_NE(e.find("broken_null_param_name.so: type 'unnamed_param_source' declares parameter 1 (of 2) without a "
                   "name"),
            std::string::npos)
      << e;
  EXPECT_EQ(r.find("unnamed_param_source"), nullptr);
}

TEST(Registry, MissingSearchPathIsReported) {
  const std::string e = load_errors({"/nonexistent/slvnav/plugins"});
  EXPECT_NE(e.find("/nonexistent/slvnav/plugins: plugin path does not exist"), std::string::npos) << e;
}

TEST(Registry, ConstructorExceptionNamesNodeAndLibrary) {
  PluginRegistry r = testing::test_registry();
  try {
    r.create(*r.find("test_throwing_ctor"), "my_node");
    FAIL() << "expected a RuntimeError";
  } catch (const RuntimeError& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("my_node: the constructor of 'test_throwing_ctor'"), std::string::npos) << m;
    EXPECT_NE(m.find("boom in constructor"), std::string::npos) << m;
  }
}

TEST(Registry, LibraryStaysLoadedWhileAnInstanceLives) {
  std::shared_ptr<Plugin> p;
  std::weak_ptr<PluginLibrary> lib;
  {
    PluginRegistry r = testing::test_registry();
    const PluginType* t = r.find("test_truth");
    lib = t->library;
    p = r.create(*t, "n");
  }  // the registry is gone ...
  ASSERT_FALSE(lib.expired());  // ... but the instance keeps its library
  Params params;
  params.set("rate", 10.0);
  params.set("speed", 1.0);
  params.set("duration", 1.0);
  params.set("bad_index", std::int64_t{-1});
  params.set("bad_kind", std::string("nan"));
  EXPECT_TRUE(p->configure(params).is_ok());  // its vtable is still mapped
  p.reset();
  EXPECT_TRUE(lib.expired());
}

}  // namespace
}  // namespace slvnav::engine
