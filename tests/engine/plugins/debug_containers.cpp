// An ordinary plugin library, built with -D_GLIBCXX_DEBUG (tests/engine/CMakeLists.txt): libstdc++'s debug
// containers change the layout of std::vector and std::map, so Params, FloorFeatures, GrayImage and Sample differ
// from the engine's while the ABI version and the build fingerprint agree. Only the size table can refuse it.
#include <slvnav/slvnav.hpp>

namespace {
class Source final : public slvnav::MeasurementSource {
 public:
  slvnav::Status configure(const slvnav::Params&) override { return slvnav::Status::ok(); }
};
const slvnav::PortDecl kOut[] = {{"truth", slvnav::SampleKind::kPose}};
}  // namespace

SLVNAV_PLUGIN_LIBRARY("debug_containers", "1.0",
                      slvnav::make_entry<Source>("debug_containers_source", "a source with debug containers")
                          .with_outputs(kOut))
