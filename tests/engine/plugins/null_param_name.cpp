// A library that declares a parameter with a null name: the engine must refuse it when it reads the manifest
// (a plugin fault, exit 3, naming the library and type) instead of failing later on the null string.
#include <slvnav/slvnav.hpp>

namespace {
class Source final : public slvnav::MeasurementSource {
 public:
  slvnav::Status configure(const slvnav::Params&) override { return slvnav::Status::ok(); }
};
const slvnav::PortDecl kOut[] = {{"truth", slvnav::SampleKind::kPose}};
const slvnav::ParamSpec kParams[] = {
    {"rate", slvnav::ParamType::kReal, "hz", "10", 1.0, 100.0, 0, nullptr, "sample rate"},
    {nullptr, slvnav::ParamType::kReal, "", "1", 0.0, 10.0, 0, nullptr, "a parameter without a name"},
};
}  // namespace

SLVNAV_PLUGIN_LIBRARY("null_param_name", "1.0",
                      slvnav::make_entry<Source>("unnamed_param_source", "a source with an unnamed parameter")
                          .with_params(kParams)
                          .with_outputs(kOut))
