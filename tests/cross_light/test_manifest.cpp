// The built module exports a manifest with the three types, their ports (the simulator's evaluation-only
// feature_truth and its floor_features beside its observations) and parameter schemas (the simulator's with the tracker's gates).
#include <slvnav/register.hpp>

#include <gtest/gtest.h>

#include <dlfcn.h>

#include <cstring>
#include <string>

namespace {

TEST(Manifest, ModuleExportsTheThreeTypes) {
  const std::string path = std::string(SLVNAV_BINARY_DIR) + "/plugins/slvnav_cross_light.so";
  void* lib = dlopen(path.c_str(), RTLD_NOW | RTLD_LOCAL);
  ASSERT_NE(lib, nullptr) << dlerror();
  using AbiFn = slvnav::abi::AbiInfo (*)();
  using ManifestFn = const slvnav::abi::Manifest* (*)();
  auto abi = reinterpret_cast<AbiFn>(dlsym(lib, "slvnav_plugin_abi"));
  auto manifest_fn = reinterpret_cast<ManifestFn>(dlsym(lib, "slvnav_plugin_manifest"));
  ASSERT_NE(abi, nullptr);
  ASSERT_NE(manifest_fn, nullptr);
  EXPECT_EQ(abi().abi_version, static_cast<std::uint32_t>(SLVNAV_ABI_VERSION));
  const slvnav::abi::Manifest* m = manifest_fn();
  ASSERT_EQ(m->entry_count, 3u);
  EXPECT_STREQ(m->fingerprint, SLVNAV_BUILD_FINGERPRINT);
  const char* names[] = {"cross_light_simulator", "cross_light_solver", "slv_chain"};
  // The simulator: 14 sensor + 1 mounting error + 3 floor pattern + 5 exposure clock + 3 track (the tracker's,
  // feature_track.hpp) + 5 own parameters, and three outputs.
  const std::uint32_t inputs[] = {1, 1, 2}, outputs[] = {3, 1, 1}, params[] = {14 + 1 + 3 + 5 + 3 + 5, 14 + 1, 2};
  for (int i = 0; i < 3; ++i) {
    const slvnav::abi::Entry& e = m->entries[i];
    EXPECT_STREQ(e.type_name, names[i]);
    EXPECT_EQ(e.role, slvnav::Role::kSource);
    EXPECT_EQ(e.input_count, inputs[i]);
    EXPECT_EQ(e.output_count, outputs[i]);
    EXPECT_EQ(e.param_count, params[i]);
    for (std::uint32_t k = 0; k < e.param_count; ++k) {
      ASSERT_NE(e.params[k].name, nullptr);
      ASSERT_NE(e.params[k].default_value, nullptr) << e.params[k].name;  // every parameter has a default
    }
    slvnav::Plugin* p = e.create();
    ASSERT_NE(p, nullptr);
    e.destroy(p);
  }
  EXPECT_STREQ(m->entries[0].inputs[0].name, "truth");
  EXPECT_STREQ(m->entries[0].outputs[0].name, "observations");
  EXPECT_EQ(m->entries[0].outputs[0].kind, slvnav::SampleKind::kCrossLight);
  EXPECT_STREQ(m->entries[0].outputs[1].name, "feature_truth");  // evaluation only: the graph refuses consumers
  EXPECT_EQ(m->entries[0].outputs[1].kind, slvnav::SampleKind::kFeatureTruth);
  EXPECT_TRUE(slvnav::evaluation_only(m->entries[0].outputs[1].kind));
  EXPECT_FALSE(slvnav::evaluation_only(m->entries[0].outputs[0].kind));
  EXPECT_STREQ(m->entries[0].outputs[2].name, "floor_features");
  EXPECT_EQ(m->entries[0].outputs[2].kind, slvnav::SampleKind::kFloorFeatures);
  for (const char* key : {"track_max", "track_max_angle", "track_max_missed"}) {
    bool found = false;
    for (std::uint32_t k = 0; k < m->entries[0].param_count; ++k) found |= std::strcmp(m->entries[0].params[k].name, key) == 0;
    EXPECT_TRUE(found) << key;
  }
  EXPECT_EQ(m->entries[1].outputs[0].kind, slvnav::SampleKind::kSlv);
  EXPECT_STREQ(m->entries[2].inputs[1].name, "initial");
  dlclose(lib);
}

}  // namespace
