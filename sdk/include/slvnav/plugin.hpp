// slvnav SDK: the plugin roles.
//
// Lifecycle, the same for every role, driven by the engine:
//   create (in the plugin library) -> configure(params) -> start(context) -> role calls ... -> stop() -> destroy
// configure() is called exactly once, with values already validated against the entry's ParamSpec and converted
// to SI. Each instance is used by one thread at a time (the engine runs methods in parallel, each with its own
// instances), so a plugin needs no locking unless it shares static state. Every call below is made by the engine
// on the thread that owns the instance; "caller" names the engine step that makes it.
//
// Errors: return Status::error("...") naming the offending file, line, key or sample. Exceptions are caught at
// the boundary by the engine and reported with the node's name, but a Status is the expected way. An aiding epoch
// that forms no measurement, or a measurement a filter refuses, is not an error: it is an Outcome (outcome.hpp).
//
// Ownership: references passed into a call are valid for that call only (copy what you keep); pointers in
// RunContext (the Reporter) are owned by the engine and valid from start() to stop(); samples passed to emit() are
// moved into the engine.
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
  /// Caller: the engine, once, after creating the instance and before start(). `params` hold every declared
  /// parameter checked against its ParamSpec and in SI (params.hpp: nothing declared needs re-checking). An error
  /// here fails the run before any data flows.
  virtual Status configure(const Params& params) = 0;
  /// Caller: the engine, once per run (a Monte Carlo run or a method), after configure() and before the first role
  /// call; a plugin resets its per-run state here (counters, random streams seeded from context.seed).
  virtual Status start(const RunContext& context) {
    (void)context;
    return Status::ok();
  }
  /// Caller: the engine, once after the last role call, also after a failed run; flush counters to the Reporter
  /// here. Must not throw.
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
  /// Caller: the engine's scenario step, once after start() for every source: a source without inputs emits all
  /// its samples with t <= context.t_end here (a file reader, a trajectory generator).
  virtual Status generate(Emitter& out) {
    (void)out;
    return Status::ok();
  }
  /// Caller: the engine's scenario step, for each input sample, in time order across all inputs (ties in
  /// input-port order). `input_port` indexes the entry's declared inputs; `sample` has that port's kind.
  virtual Status consume(int input_port, const Sample& sample, Emitter& out) {
    (void)input_port;
    (void)sample;
    (void)out;
    return Status::ok();
  }
  /// Caller: the engine's scenario step, once after the last input sample (emit what is still buffered).
  virtual Status finish(Emitter& out) {
    (void)out;
    return Status::ok();
  }
};

/// A propagator owns one method's nominal navigation state: it integrates IMU samples (strapdown mechanization)
/// and provides the discrete error-state transition over the interval since the previous filter time update.
class SLVNAV_API Propagator : public Plugin {
 public:
  /// Caller: the method runner, once after start(), before the first propagate(). Sets the nominal state (world
  /// ENU, body FLU, SI) at time x0.t: the declared initial state plus its declared error, never the truth.
  virtual Status initialize(const NavState& x0) = 0;
  /// Caller: the method runner, for each IMU interval in time order. Advances the nominal state from a.t to b.t
  /// (b.t > a.t, a.t == state().t), where a and b are the body-frame IMU readings (rad/s, m/s^2) at the two ends of
  /// the interval. When the engine splits an IMU interval at an aiding measurement's timestamp, b is linearly
  /// interpolated between the two real samples.
  virtual void propagate(const ImuSample& a, const ImuSample& b) = 0;
  /// Caller: the method runner, just before each filter time update; never when start() had
  /// transitions_used = false. Returns the error-state transition accumulated since the previous call (or
  /// initialize()) and resets the accumulation.
  virtual ErrorTransition take_transition() = 0;
  /// Caller: the method runner, after every propagate() and correct(); the reference stays valid until the next
  /// non-const call.
  virtual const NavState& state() const = 0;
  /// Caller: the method runner, after an accepted update: closed-loop feedback of the estimated error state
  /// (nav_state.hpp gives the state order and the sign convention).
  virtual void correct(const ErrorVector& dx) = 0;
  /// Caller: the method runner, once after initialize(), to hand the filter its P0: the initial error covariance
  /// the configuration implies (initial sigmas, bias sigmas), in the error-state order and units of nav_state.hpp.
  virtual ErrorMatrix initial_covariance() const = 0;
};

/// A measurement model turns one aiding sample plus the nominal state into a Linearization (z, H, R).
/// It may remember earlier epochs (relative measurements) and may ask the filter to clone part of the state.
class SLVNAV_API MeasurementModel : public Plugin {
 public:
  // The sample kind a model accepts is its entry's single declared input port; the engine refuses to wire any
  // other channel to it.
  /// Caller: the method runner, just before each linearize() of a method that has a filter, with the filter's
  /// 18-state error covariance after the time update to the sample's time: the prior's uncertainty, for models
  /// whose data association depends on it (which floor cells the INS cannot exclude). Default: ignored.
  virtual void prior_covariance(const ErrorMatrix& P) { (void)P; }
  /// Caller: the method runner, for each sample of the aiding channel, with the nominal state propagated exactly
  /// to the sample's time. `out` arrives default-constructed (dim 0, every matrix zero, no clone flags): fill the
  /// rows used. Returns Outcome::kOk when `out` holds a measurement (or, with dim = 0 and clone_after_update, a
  /// clone request only); otherwise the code of why none was formed (first epoch, identity change, a gate in the
  /// model), which the engine writes and counts; `out` is then ignored.
  virtual Outcome linearize(const Sample& sample, const NavState& predicted, Linearization& out) = 0;
  /// Caller: the method runner, after every linearize() of a sample, whether it formed a measurement or not and
  /// whether the filter accepted it or not, with the state after the update and feedback at the same epoch (the
  /// predicted state when nothing was fused) and the filter's result (default-constructed when nothing was
  /// fused). Relative models remember this state as their next epoch k-1.
  virtual void on_corrected(const Sample& sample, const NavState& corrected, const UpdateResult& result) {
    (void)sample;
    (void)corrected;
    (void)result;
  }
  /// Caller: the method runner, after each on_corrected(). The model's own state (e.g. a data association's
  /// "acquiring", "tracking", "lost"), static text that outlives the call; the engine writes it per epoch in
  /// updates.csv (column model_state). Default: empty.
  virtual const char* state_label() const { return ""; }
};

/// A filter owns the error-state covariance (and any noise estimator). It never sees the nominal state: the
/// propagator integrates, the model linearises, the filter estimates dx, the engine feeds dx back.
class SLVNAV_API Filter : public Plugin {
 public:
  /// Caller: the method runner, once after start(), before the first predict(), with the propagator's
  /// initial_covariance() (possibly with the rest initialisation's blocks).
  virtual Status initialize(const ErrorMatrix& P0) = 0;
  /// Caller: the method runner, before each measurement update whose time is later than the last time update,
  /// with the propagator's take_transition() (eq 42).
  virtual void predict(const ErrorTransition& transition) = 0;
  /// Caller: the method runner, for each measurement a model formed, with Linearization::source set to the
  /// aiding entry's index. Measurement update (eqs 43-45). `dx` arrives zero. On acceptance writes the error
  /// estimate to dx (the engine feeds it back and the filter's own error state is reset to zero) and returns
  /// outcome kOk; on rejection dx stays zero, the covariance is unchanged and the result's outcome says why.
  virtual UpdateResult update(const Linearization& measurement, ErrorVector& dx) = 0;
  /// Caller: the method runner, before each linearize() (for prior_covariance) and for the outputs. The current
  /// error covariance (18 x 18 part); valid until the next non-const call.
  virtual const ErrorMatrix& covariance() const = 0;
};

}  // namespace slvnav
