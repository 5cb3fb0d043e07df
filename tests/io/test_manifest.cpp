// The built slvnav_csv_io module exports a manifest the engine can trust: ABI, entries, roles, ports, parameters.
#include <slvnav/register.hpp>

#include <gtest/gtest.h>

#include <dlfcn.h>

#include <cstring>
#include <set>
#include <string>

namespace {

using ManifestFn = const slvnav::abi::Manifest* (*)();
using AbiFn = slvnav::abi::AbiInfo (*)();

class ModuleTest : public ::testing::Test {
 protected:
  void SetUp() override {
    handle_ = dlopen(SLVNAV_CSV_IO_MODULE, RTLD_NOW | RTLD_LOCAL);
    ASSERT_NE(handle_, nullptr) << dlerror();
  }
  void TearDown() override {
    if (handle_ != nullptr) dlclose(handle_);
  }
  template <typename Fn>
  Fn symbol(const char* name) {
    return reinterpret_cast<Fn>(dlsym(handle_, name));
  }
  void* handle_ = nullptr;
};

const slvnav::abi::Entry* find_entry(const slvnav::abi::Manifest& m, const char* name) {
  for (std::uint32_t i = 0; i < m.entry_count; ++i) {
    if (std::strcmp(m.entries[i].type_name, name) == 0) return &m.entries[i];
  }
  return nullptr;
}

TEST_F(ModuleTest, ExportsAbiAndManifest) {
  const auto abi = symbol<AbiFn>("slvnav_plugin_abi");
  const auto manifest_fn = symbol<ManifestFn>("slvnav_plugin_manifest");
  ASSERT_NE(abi, nullptr);
  ASSERT_NE(manifest_fn, nullptr);
  EXPECT_EQ(abi().abi_version, static_cast<std::uint32_t>(SLVNAV_ABI_VERSION));
  EXPECT_EQ(abi().manifest_size, sizeof(slvnav::abi::Manifest));
  const slvnav::abi::Manifest& m = *manifest_fn();
  EXPECT_STREQ(m.fingerprint, SLVNAV_BUILD_FINGERPRINT);
  EXPECT_STREQ(m.library_name, "slvnav_csv_io");
  ASSERT_EQ(m.entry_count, 2u);
}

TEST_F(ModuleTest, EntriesAreSourcesWithOneOutputAndDeclaredParameters) {
  const auto manifest_fn = symbol<ManifestFn>("slvnav_plugin_manifest");
  ASSERT_NE(manifest_fn, nullptr);
  const slvnav::abi::Manifest& m = *manifest_fn();
  struct Expected {
    const char* type;
    const char* port;
    slvnav::SampleKind kind;
    std::set<std::string> params;
  };
  const Expected expected[] = {
      {"imu_csv", "imu", slvnav::SampleKind::kImu,
       {"path", "format", "columns", "delimiter", "time_unit", "gyro_unit", "accel_unit", "sensor_to_body",
        "skip_header_lines", "on_bad_row", "sensor_yaml", "gap_warn_factor", "max_gap"}},
      {"mocap_csv", "pose", slvnav::SampleKind::kPose,
       {"path", "format", "columns", "delimiter", "time_unit", "sensor_to_body", "skip_header_lines",
        "on_bad_row", "sensor_yaml", "time_offset"}},
  };
  for (const Expected& e : expected) {
    const slvnav::abi::Entry* entry = find_entry(m, e.type);
    ASSERT_NE(entry, nullptr) << e.type;
    EXPECT_EQ(entry->role, slvnav::Role::kSource);
    EXPECT_EQ(entry->input_count, 0u);
    ASSERT_EQ(entry->output_count, 1u);
    EXPECT_STREQ(entry->outputs[0].name, e.port);
    EXPECT_EQ(entry->outputs[0].kind, e.kind);
    std::set<std::string> names;
    for (std::uint32_t i = 0; i < entry->param_count; ++i) {
      const slvnav::ParamSpec& p = entry->params[i];
      names.insert(p.name);
      EXPECT_NE(p.doc, nullptr);
      if (p.type == slvnav::ParamType::kChoice && p.default_value != nullptr) {
        // The default must be one of the choices, or the engine would refuse its own default.
        const std::string choices = std::string("|") + p.choices + "|";
        EXPECT_NE(choices.find(std::string("|") + p.default_value + "|"), std::string::npos) << p.name;
      }
    }
    EXPECT_EQ(names, e.params) << e.type;
    // The module creates and destroys its own instances.
    slvnav::Plugin* plugin = entry->create();
    ASSERT_NE(plugin, nullptr);
    EXPECT_NE(dynamic_cast<slvnav::MeasurementSource*>(plugin), nullptr);
    entry->destroy(plugin);
  }
}

}  // namespace
