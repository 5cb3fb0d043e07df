// The SDK test kit (sdk/include/slvnav/testing.hpp), built on the engine's own parameter checker.
#include <slvnav/testing.hpp>

#include <slvnav/engine/config_tree.hpp>
#include <slvnav/engine/params_check.hpp>

#include <stdexcept>

namespace slvnav::testing {
namespace {

Params check(const ParamSpec* specs, std::size_t count, const std::string& yaml, engine::Diagnostics& diag) {
  const engine::ConfigNode node = engine::parse_config_text(yaml, "<test params>", diag);
  if (!diag.empty()) return Params();
  return engine::check_params(&node, node.mark, "test", specs, count, "", diag);
}

}  // namespace

Params params_from_yaml(const ParamSpec* specs, std::size_t count, const std::string& yaml) {
  engine::Diagnostics diag;
  Params p = check(specs, count, yaml, diag);
  if (!diag.empty()) throw std::invalid_argument(diag.str());
  return p;
}

std::string param_errors(const ParamSpec* specs, std::size_t count, const std::string& yaml) {
  engine::Diagnostics diag;
  check(specs, count, yaml, diag);
  return diag.str();
}

SourceRun run_source(MeasurementSource& source, const Params& params,
                     const std::vector<std::pair<int, Sample>>& inputs, RunContext context) {
  SourceRun run;
  if (context.node_name.empty()) context.node_name = "test_node";
  context.reporter = &run.reporter;
  if (!(run.status = source.configure(params))) return run;
  if (!(run.status = source.start(context))) return run;
  run.status = source.generate(run.out);
  for (std::size_t i = 0; run.status && i < inputs.size(); ++i)
    run.status = source.consume(inputs[i].first, inputs[i].second, run.out);
  if (run.status) run.status = source.finish(run.out);
  source.stop();
  return run;
}

std::vector<ModelEpoch> run_model(MeasurementModel& model, const Params& params,
                                  const std::vector<std::pair<Sample, NavState>>& epochs, Status& status,
                                  const ErrorMatrix* prior, RunContext context) {
  std::vector<ModelEpoch> out;
  RecordingReporter reporter;
  if (context.node_name.empty()) context.node_name = "test_model";
  if (context.reporter == nullptr) context.reporter = &reporter;
  if (!(status = model.configure(params))) return out;
  if (!(status = model.start(context))) return out;
  for (const auto& [sample, state] : epochs) {
    ModelEpoch e;
    if (prior != nullptr) model.prior_covariance(*prior);
    e.outcome = model.linearize(sample, state, e.measurement);
    UpdateResult none;
    model.on_corrected(sample, state, none);
    out.push_back(std::move(e));
  }
  model.stop();
  return out;
}

}  // namespace slvnav::testing
