// One library whose manifest offers the same type name twice: the engine must refuse the library, naming the type.
#include <slvnav/slvnav.hpp>

namespace {
class Source final : public slvnav::MeasurementSource {
 public:
  slvnav::Status configure(const slvnav::Params&) override { return slvnav::Status::ok(); }
};
const slvnav::PortDecl kOut[] = {{"truth", slvnav::SampleKind::kPose}};
}  // namespace

SLVNAV_PLUGIN_LIBRARY("twice_in_library", "1.0",
                      slvnav::make_entry<Source>("twice_source", "the first twice_source").with_outputs(kOut),
                      slvnav::make_entry<Source>("twice_source", "the second twice_source").with_outputs(kOut))
