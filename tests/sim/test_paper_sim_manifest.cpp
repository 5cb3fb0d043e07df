// The built module exports a manifest with both types, their ports and their parameter schemas.
#include <slvnav/register.hpp>

#include <gtest/gtest.h>

#include <dlfcn.h>

#include <cstring>
#include <string>

namespace {

TEST(PaperSimManifest, ModuleDeclaresBothSources) {
  const std::string path = std::string(SLVNAV_BINARY_DIR) + "/plugins/slvnav_paper_sim.so";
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
  EXPECT_STREQ(m->fingerprint, SLVNAV_BUILD_FINGERPRINT);
  EXPECT_STREQ(m->library_name, "slvnav_paper_sim");
  ASSERT_EQ(m->entry_count, 2u);

  const slvnav::abi::Entry& traj = m->entries[0];
  EXPECT_STREQ(traj.type_name, "paper_trajectory");
  EXPECT_EQ(traj.role, slvnav::Role::kSource);
  EXPECT_EQ(traj.input_count, 0u);
  ASSERT_EQ(traj.output_count, 1u);
  EXPECT_STREQ(traj.outputs[0].name, "truth");
  EXPECT_EQ(traj.outputs[0].kind, slvnav::SampleKind::kPose);

  const slvnav::abi::Entry& imu = m->entries[1];
  EXPECT_STREQ(imu.type_name, "imu_simulator");
  EXPECT_EQ(imu.role, slvnav::Role::kSource);
  ASSERT_EQ(imu.input_count, 1u);
  EXPECT_STREQ(imu.inputs[0].name, "truth");
  EXPECT_EQ(imu.inputs[0].kind, slvnav::SampleKind::kPose);
  ASSERT_EQ(imu.output_count, 1u);
  EXPECT_STREQ(imu.outputs[0].name, "imu");
  EXPECT_EQ(imu.outputs[0].kind, slvnav::SampleKind::kImu);

  // Every parameter has a default and a doc line, so a YAML node with only `type:` is complete.
  for (const slvnav::abi::Entry* e : {&traj, &imu}) {
    ASSERT_GT(e->param_count, 0u);
    for (std::uint32_t i = 0; i < e->param_count; ++i) {
      EXPECT_NE(e->params[i].default_value, nullptr) << e->params[i].name;
      EXPECT_GT(std::strlen(e->params[i].doc), 0u) << e->params[i].name;
    }
  }
  // Create and destroy inside the library.
  slvnav::Plugin* p = traj.create();
  ASSERT_NE(dynamic_cast<slvnav::MeasurementSource*>(p), nullptr);
  traj.destroy(p);
  dlclose(lib);
}

}  // namespace
