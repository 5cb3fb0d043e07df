// Registers a type name that slvnav_test_plugins already registers.
#include <slvnav/slvnav.hpp>

namespace {
class Dup final : public slvnav::MeasurementSource {
 public:
  slvnav::Status configure(const slvnav::Params&) override { return slvnav::Status::ok(); }
};
const slvnav::PortDecl kOut[] = {{"truth", slvnav::SampleKind::kPose}};
}  // namespace

SLVNAV_PLUGIN_LIBRARY("duplicate_type", "1.0", slvnav::make_entry<Dup>("test_truth", "a second test_truth").with_outputs(kOut))
