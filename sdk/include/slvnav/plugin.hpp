// slvnav SDK: the plugin roles.
//
// Lifecycle, the same for every role, driven by the engine:
//   create (in the plugin library) -> configure(params) -> start(context) -> role calls ... -> stop() -> destroy
// configure() is called exactly once, with values already validated against the entry's ParamSpec and converted
// to SI. Each instance is used by one thread at a time (the engine runs methods in parallel, each with its own
// instances), so a plugin needs no locking unless it shares static state.
//
// Errors: return Status::error("...") naming the offending file, line, key or sample. Exceptions are caught at
// the boundary by the engine and reported with the node's name, but a Status is the expected way.
#pragma once

#include <slvnav/nav_state.hpp>
#include <slvnav/params.hpp>
#include <slvnav/status.hpp>

#include <cstdint>
#include <string>

// The role classes keep default visibility even in plugins built with hidden visibility, so that their type
// information is one and the same on both sides of the boundary.
#if defined(_WIN32)
#define SLVNAV_API
#else
#define SLVNAV_API __attribute__((visibility("default")))
#endif

namespace slvnav {

/// Where a plugin reports what is not an error: a warning (printed by the engine, with the node's name, the
/// first few times) and counted events such as rejected rows or dropped frames (summed into summary.json under
/// the node's name). Valid between start() and stop(); called from the thread that calls the plugin.
class SLVNAV_API Reporter {
 public:
  virtual ~Reporter() = default;
  virtual void warn(const std::string& message) = 0;
  /// Adds `n` to the counter `what` (snake_case, e.g. "rows_rejected_nan").
  virtual void count(const std::string& what, std::int64_t n = 1) = 0;
};

/// What the engine tells a plugin instance about the run it belongs to.
struct RunContext {
  std::string node_name;       ///< the node's (or method's) name in the YAML graph
  std::uint64_t seed = 0;      ///< derived from the run's seed and the node name: each node has its own stream
  /// Simulating sources (no inputs, no file) produce samples with t in [0, t_end]: a simulated run's clock
  /// starts at 0. File readers emit their file's own clock; the engine crops every stream to `duration_s` after
  /// the earliest sample. t_end is the largest int64 when the run sets no duration. Zero for non-source roles.
  Timestamp t_end = 0;
  std::string config_dir;      ///< folder of the YAML file (paths in Params are already resolved)
  Reporter* reporter = nullptr;  ///< never null when the engine calls start(); owned by the engine
  /// Propagators only: false when nothing in this run calls take_transition() (a method without a filter), so the
  /// error-state transition and its Q_d need not be accumulated.
  bool transitions_used = true;
};

enum class Role : int { kSource = 0, kPropagator = 1, kFilter = 2, kMeasurementModel = 3 };

inline const char* role_name(Role r) {
  switch (r) {
    case Role::kSource: return "source";
    case Role::kPropagator: return "propagator";
    case Role::kFilter: return "filter";
    case Role::kMeasurementModel: return "measurement_model";
  }
  return "?";
}

/// Base of all roles: the lifecycle.
class SLVNAV_API Plugin {
 public:
  virtual ~Plugin() = default;
  /// Called once by the engine with validated SI parameters, before start().
  virtual Status configure(const Params& params) = 0;
  /// Called once before the first role call.
  virtual Status start(const RunContext& context) {
    (void)context;
    return Status::ok();
  }
  /// Called once after the last role call, also after a failed run.
  virtual void stop() {}
};

/// A named, typed port. Ports are declared statically in the plugin's manifest entry (register.hpp), so the
/// engine can wire and check the graph before creating any plugin. Port indices follow declaration order.
struct PortDecl {
  const char* name;
  SampleKind kind;
};

/// Where a source puts its samples. Called by the source from inside generate(), consume() or finish().
class SLVNAV_API Emitter {
 public:
  virtual ~Emitter() = default;
  /// `port` indexes the entry's declared outputs. Samples of one port must be emitted in increasing time; the
  /// engine drops (and counts) samples that are out of order, repeated or not finite.
  virtual void emit(int port, Sample sample) = 0;
};

/// A measurement source: produces samples on its declared output ports, possibly from samples on its declared
/// input ports (a simulator consumes the truth trajectory; the solver consumes cross-light observations).
/// The YAML `inputs:` map links each input port to another node's output.
/// Scenario nodes run once per run or comparison, before any method; their output is recorded and replayed.
class SLVNAV_API MeasurementSource : public Plugin {
 public:
  /// Called once after start() for every source: a source without inputs emits all its samples with
  /// t <= context.t_end here (a file reader, a trajectory generator).
  virtual Status generate(Emitter& out) {
    (void)out;
    return Status::ok();
  }
  /// Called for each input sample, in time order across all inputs (ties in input-port order).
  virtual Status consume(int input_port, const Sample& sample, Emitter& out) {
    (void)input_port;
    (void)sample;
    (void)out;
    return Status::ok();
  }
  /// Called after the last input sample.
  virtual Status finish(Emitter& out) {
    (void)out;
    return Status::ok();
  }
};

/// A propagator owns one method's nominal navigation state: it integrates IMU samples (strapdown mechanization)
/// and provides the discrete error-state transition over the interval since the previous filter time update.
class SLVNAV_API Propagator : public Plugin {
 public:
  /// Sets the nominal state at time x0.t. Called once before the first propagate().
  virtual Status initialize(const NavState& x0) = 0;
  /// Advances the nominal state from a.t to b.t (b.t > a.t, a.t == state().t), where a and b are the body-frame
  /// IMU readings at the two ends of the interval. When the engine splits an IMU interval at an aiding
  /// measurement's timestamp, b is linearly interpolated between the two real samples.
  virtual void propagate(const ImuSample& a, const ImuSample& b) = 0;
  /// The error-state transition accumulated since the previous call (or initialize()); resets the accumulation.
  /// Called by the engine just before each filter time update, never when start() had transitions_used = false.
  virtual ErrorTransition take_transition() = 0;
  /// The current nominal state.
  virtual const NavState& state() const = 0;
  /// Closed-loop feedback of an estimated error state (see nav_state.hpp for the sign convention).
  virtual void correct(const ErrorVector& dx) = 0;
  /// Initial error covariance P0 implied by the propagator's configuration (initial sigmas, bias sigmas).
  virtual ErrorMatrix initial_covariance() const = 0;
};

/// A measurement model turns one aiding sample plus the nominal state into a Linearization (z, H, R).
/// It may remember earlier epochs (relative measurements) and may ask the filter to clone part of the state.
class SLVNAV_API MeasurementModel : public Plugin {
 public:
  // The sample kind a model accepts is its entry's single declared input port; the engine refuses to wire any
  // other channel to it.
  /// Called by the engine just before each linearize() of a method that has a filter, with the filter's 18-state
  /// error covariance after the time update to the sample's time: the prior's uncertainty, for models whose data
  /// association depends on it (which floor cells the INS cannot exclude). Default: ignored.
  virtual void prior_covariance(const ErrorMatrix& P) { (void)P; }
  /// Called by the engine with the nominal state propagated exactly to the sample's time. Returns false when no
  /// measurement can be formed (first epoch, identity change, gate in the model); `reason` names why (static text).
  virtual bool linearize(const Sample& sample, const NavState& predicted, Linearization& out,
                         const char** reason) = 0;
  /// Called after every linearize() of a sample, whether it formed a measurement or not and whether the filter
  /// accepted it or not, with the state after the update and feedback at the same epoch (the predicted state when
  /// nothing was fused). Relative models remember this state as their next epoch k-1.
  virtual void on_corrected(const Sample& sample, const NavState& corrected, const UpdateResult& result) {
    (void)sample;
    (void)corrected;
    (void)result;
  }
  /// The model's own state after the last on_corrected() (e.g. a data association's "acquiring", "tracking",
  /// "lost"), static text; the engine writes it per epoch in updates.csv (column model_state). Default: empty.
  virtual const char* state_label() const { return ""; }
};

/// A filter owns the error-state covariance (and any noise estimator). It never sees the nominal state: the
/// propagator integrates, the model linearises, the filter estimates dx, the engine feeds dx back.
class SLVNAV_API Filter : public Plugin {
 public:
  /// Sets P0. Called once before the first predict().
  virtual Status initialize(const ErrorMatrix& P0) = 0;
  /// Time update with the propagator's transition (eq 42).
  virtual void predict(const ErrorTransition& transition) = 0;
  /// Measurement update (eqs 43-45). On acceptance writes the error estimate to dx (the engine feeds it back and
  /// the filter's own error state is reset to zero); on rejection dx is zero and the covariance is unchanged.
  virtual UpdateResult update(const Linearization& measurement, ErrorVector& dx) = 0;
  /// The current error covariance (18 x 18 part).
  virtual const ErrorMatrix& covariance() const = 0;
};

}  // namespace slvnav
