// A library with the right ABI version and struct sizes but another build fingerprint (as if built with another
// Eigen).
#include <slvnav/register.hpp>

namespace {
const std::uint32_t kSizes[] = {SLVNAV_ABI_STRUCTS(SLVNAV_ABI_STRUCT_SIZE)};
const slvnav::abi::Manifest kManifest{SLVNAV_ABI_VERSION, sizeof(slvnav::abi::Manifest), slvnav::abi::kStructCount,
                                      kSizes, "gcc-itanium eigen=3.3.7 novec", "bad_fingerprint", "1.0", 0, nullptr};
}
extern "C" SLVNAV_EXPORT slvnav::abi::AbiInfo slvnav_plugin_abi() {
  return slvnav::abi::AbiInfo{SLVNAV_ABI_VERSION, sizeof(slvnav::abi::Manifest)};
}
extern "C" SLVNAV_EXPORT const slvnav::abi::Manifest* slvnav_plugin_manifest() { return &kManifest; }
