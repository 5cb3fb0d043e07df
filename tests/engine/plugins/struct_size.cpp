// A library with the right ABI version, Manifest size and fingerprint, built as if against an SDK whose ParamSpec
// gained a member (8 bytes) without a version bump: the engine must refuse it from the size table alone, naming
// ParamSpec and both sizes, before it reads the entries (this one's entry would be read with the wrong stride).
#include <slvnav/register.hpp>

#include <cstring>

namespace {
class Source final : public slvnav::MeasurementSource {
 public:
  slvnav::Status configure(const slvnav::Params&) override { return slvnav::Status::ok(); }
};
const slvnav::PortDecl kOut[] = {{"truth", slvnav::SampleKind::kPose}};
const slvnav::abi::Entry kEntries[] = {
    slvnav::make_entry<Source>("struct_size_source", "a source from a library with another ParamSpec")
        .with_outputs(kOut)};

const std::uint32_t* sizes() {
  static std::uint32_t s[] = {SLVNAV_ABI_STRUCTS(SLVNAV_ABI_STRUCT_SIZE)};
  for (std::uint32_t i = 0; i < slvnav::abi::kStructCount; ++i)
    if (std::strcmp(slvnav::abi::kStructNames[i], "ParamSpec") == 0) s[i] += 8;
  return s;
}
}  // namespace

extern "C" SLVNAV_EXPORT slvnav::abi::AbiInfo slvnav_plugin_abi() {
  return slvnav::abi::AbiInfo{SLVNAV_ABI_VERSION, sizeof(slvnav::abi::Manifest)};
}
extern "C" SLVNAV_EXPORT const slvnav::abi::Manifest* slvnav_plugin_manifest() {
  static const slvnav::abi::Manifest manifest{SLVNAV_ABI_VERSION, sizeof(slvnav::abi::Manifest),
                                              slvnav::abi::kStructCount, sizes(), SLVNAV_BUILD_FINGERPRINT,
                                              "struct_size", "1.0", 1, kEntries};
  return &manifest;
}
