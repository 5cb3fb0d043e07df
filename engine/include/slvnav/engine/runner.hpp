// slvnav engine: executing a RunPlan. The scenario runs once; its recorded streams are replayed unchanged into
// every method, so methods differ only in what their configuration says.
#pragma once

#include <slvnav/engine/graph.hpp>
#include <slvnav/nav_state.hpp>

#include <atomic>
#include <cstdio>
#include <memory>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

namespace slvnav::engine {

/// What a node or method reported: counters (summed) and warnings (the first few kept verbatim).
struct Report {
  std::map<std::string, std::int64_t> counters;
  std::vector<std::string> warnings;
  std::int64_t warnings_total = 0;
};

/// One vector per alternative of Sample, in its order (SampleKind): a stream holds the one of its kind.
using SampleVectors =
    std::variant<std::vector<ImuSample>, std::vector<PoseSample>, std::vector<CrossLightObservation>,
                 std::vector<SlvMeasurement>, std::vector<VectorMeasurement>, std::vector<GrayImage>,
                 std::vector<FeatureTruth>, std::vector<FloorFeatures>>;

class Spool;

/// One recorded output port, its samples in their own type (an ImuSample is 56 bytes, a PoseSample 232, a
/// CrossLightObservation 80, against 376 for the Sample variant, as large as its largest alternative), either held
/// in `samples` or, for a spooled stream (run_scenario's `bounded`), in a file of the scenario's spool folder
/// (stream_spool.cpp) read back through StreamReader. Written by run_scenario() (push, crop_after, seal, release)
/// on the thread that runs its node; read-only afterwards, by every method's thread at once (each through its own reader).
struct Stream {
  /// Empty, holding the vector of kind `k`.
  explicit Stream(SampleKind k = SampleKind::kImu);

  SampleKind kind;
  SampleVectors samples;  ///< the samples of a held stream (empty when spooled)
  /// The samples' file when spooled (run_scenario() with `bounded`); null when held.
  std::shared_ptr<Spool> spool;

  /// The held samples as their type, which must be the stream's kind's (std::bad_variant_access otherwise); a
  /// spooled stream throws std::logic_error (read it with StreamReader).
  template <typename T>
  const std::vector<T>& of() const {
    check_held();
    return std::get<std::vector<T>>(samples);
  }
  const std::vector<ImuSample>& imu() const { return of<ImuSample>(); }
  const std::vector<PoseSample>& poses() const { return of<PoseSample>(); }

  std::size_t size() const { return count_; }
  bool empty() const { return size() == 0; }
  /// Time of the first and of the last sample (of a non-empty stream, held or spooled).
  Timestamp first_time() const { return first_t_; }
  Timestamp last_time() const { return last_t_; }
  /// Time of held sample i; sample i as the variant (a copy). Held streams only (std::logic_error otherwise).
  Timestamp time(std::size_t i) const;
  Sample sample(std::size_t i) const;
  /// Appends `s`, which is of the stream's kind and later than the last sample (RecordingEmitter checked both).
  void push(Sample&& s);
  /// Removes the samples after `t_max`.
  void crop_after(Timestamp t_max);
  /// A spooled stream: flushes its file, after which readers may open it (run_scenario, once the producer is done).
  void seal();
  /// Frees the samples (a spooled stream's file is removed), keeping their count (run_scenario's release_unread).
  void release();
  /// The samples recorded (after the crop), released or not: summary.json's counts.
  std::size_t recorded() const { return size() + released; }
  std::size_t released = 0;  ///< samples freed by release()

 private:
  void check_held() const;
  std::size_t count_ = 0;
  Timestamp first_t_ = 0, last_t_ = 0;
};

/// Reads a stream's samples in order, one at a time, from its vector or, spooled, from its file through a buffer
/// of its own (64 KiB, filled by read(2); a record larger than that grows it to the record), each record decoded
/// where it lies in the buffer: what every consumer of a scenario stream uses (the scenario's consumer nodes,
/// run_method, the Evaluator, the reference's files), so that a spooled stream is never held whole. One reader per
/// thread; the stream must not change while it is read. A spool file that ends early or holds a record that does
/// not parse is a RuntimeError naming the file (and the sample's index where it ends).
class StreamReader {
 public:
  explicit StreamReader(const Stream& stream);
  ~StreamReader();
  StreamReader(const StreamReader&) = delete;
  StreamReader& operator=(const StreamReader&) = delete;

  bool done() const { return index_ >= stream_.size(); }
  /// Index of the current sample in the stream (== size() when done).
  std::size_t index() const { return index_; }
  /// The current sample (not done()): its time, the variant, or its alternative T (the stream's kind's).
  Timestamp time() const { return time_of(current_); }
  const Sample& sample() const { return current_; }
  template <typename T>
  const T& get() const {
    return std::get<T>(current_);
  }
  /// To the next sample.
  void next();
  /// Back to the first sample.
  void rewind();

 private:
  void load();
  bool fill(std::size_t want);
  bool refill(std::size_t want);
  const Stream& stream_;
  std::size_t index_ = 0;
  Sample current_;
  int fd_ = -1;                     ///< the spool file, when spooled
  std::unique_ptr<char[]> buffer_;  ///< the file's bytes [read_end_ - end_, read_end_) (left uninitialised)
  std::size_t capacity_ = 0;        ///< buffer_'s size
  std::size_t begin_ = 0;           ///< the next record's first byte in buffer_ (end_ when none is there yet)
  std::size_t end_ = 0;             ///< the bytes read into buffer_
  std::uint64_t read_end_ = 0;      ///< the file offset up to which it has been read
};

/// The reference (or any pose stream) interpolated at times that mostly grow (interpolate_pose's result, bit for
/// bit): a StreamReader keeps the two samples around the last time asked, so that scoring a method reads the
/// stream once; a time before them starts the reader over. Callers: the Evaluator, run_method's initial state.
class PoseInterpolator {
 public:
  explicit PoseInterpolator(const Stream& poses);
  /// False outside the stream's span.
  bool at(Timestamp t, PoseSample& out);

 private:
  const Stream& stream_;
  StreamReader reader_;
  PoseSample a_, b_;  ///< consecutive samples, a_.t <= the last time asked (when have_a_)
  bool have_a_ = false, have_b_ = false;
};

/// Everything the scenario produced.
struct ScenarioData {
  std::vector<std::vector<Stream>> outputs;  ///< [node][port], nodes in plan order
  std::vector<Report> reports;               ///< per node (also holds the engine's own drop counters)
  Timestamp t0 = 0;                          ///< earliest sample time (start of the crop window)
  /// The spool folder of a bounded run (removed with the last copy of the data); null when every stream is held.
  std::shared_ptr<const void> spool_folder;
  const Stream& stream(const ChannelRef& c) const {
    return outputs[static_cast<std::size_t>(c.node)][static_cast<std::size_t>(c.port)];
  }
};

/// One estimated state as written to the outputs.
struct TrajectoryPoint {
  Timestamp t = 0;
  Mat3 C_bw = Mat3::Identity();
  Vec3 p_w = Vec3::Zero();
  Vec3 v_w = Vec3::Zero();
  bool has_covariance = false;
  Mat3 P_att = Mat3::Zero();  ///< covariance of phi (rad^2), world frame
  Mat3 P_pos = Mat3::Zero();  ///< covariance of dP (m^2)
};

/// One aiding epoch as the filter saw it.
struct UpdateRecord {
  Timestamp t = 0;
  int aiding = 0;       ///< index into MethodSpec::aiding
  bool formed = false;  ///< the model produced a measurement
  UpdateResult result;
  std::string reason;   ///< why not formed or not accepted
  const char* model_state = "";  ///< MeasurementModel::state_label() after the epoch (static text)
};

/// What the rest-segment initialisation found and chose (initial_state with bias, roll_pitch or imu_noise: rest),
/// for summary.json. Filled by the method runner.
struct RestInitReport {
  RestSegment segment;    ///< sample indices count from the method's first IMU sample
  RestStatistics stats;   ///< body frame, SI
  RestInitResult result;  ///< the initial attitude and biases (NavState conventions) and their covariance
  double gravity = 0.0;   ///< g used for the accelerometer bias along gravity, m/s^2
  bool gravity_from_rest = false;
  /// imu_noise: rest: the densities handed to the propagator (isotropic density x noise_inflation), SI.
  bool noise_applied = false;
  double noise_inflation = 1.0;
  double gyro_arw = 0.0;     ///< rad/sqrt(s)
  double accel_white = 0.0;  ///< (m/s^2)/sqrt(Hz)
  /// sqrt(diag P0) after the rest's blocks were put in (phi world, rad; eps_b + eps_r, rad/s; nabla, m/s^2).
  Vec3 p0_sigma_attitude = Vec3::Zero();
  Vec3 p0_sigma_gyro_bias = Vec3::Zero();
  Vec3 p0_sigma_accel_bias = Vec3::Zero();
};

/// The aiding epochs of a method counted as they happen, for summary.json and Monte Carlo (the rows themselves may
/// have gone to a file, RowSink).
struct UpdateTally {
  std::size_t epochs = 0;    ///< aiding epochs (rows of updates.csv)
  std::size_t formed = 0;    ///< of which the model formed a measurement
  std::size_t accepted = 0;  ///< of which the filter accepted it
  double nis_sum_accepted = 0.0;  ///< NIS summed over the accepted ones, in epoch order
};

struct MethodResult {
  std::string name;
  /// Set when the method's initial state used a rest segment.
  std::optional<RestInitReport> rest_init;
  /// Per aiding entry: sqrt(diag R) of the last measurement its model formed (the nominal noise, before any
  /// adaptation by the filter), in the model's units; empty when it formed none. nominal_noise_units: the unit
  /// of each row (Linearization::row_units; "undeclared" when the model gave none).
  std::vector<std::vector<double>> nominal_noise_sigma;
  std::vector<std::vector<std::string>> nominal_noise_units;
  /// The rows, unless they went to a RowSink (then empty; `points` and `tally` count them either way).
  std::vector<TrajectoryPoint> trajectory;
  std::vector<UpdateRecord> updates;
  std::size_t points = 0;  ///< trajectory points produced
  UpdateTally tally;
  Report report;
};

/// The median of the steps between consecutive samples (0 for fewer than two), from a count of each distinct step
/// (a stream read once, as few entries as distinct steps). Callers: run_scenario's IMU gap check and run_method's
/// gap split (limits.imu_gaps), which must agree on what a gap is.
Timestamp median_step(const std::vector<ImuSample>& samples);
Timestamp median_step(const Stream& imu);
/// Where run_method() puts a method's rows instead of MethodResult::trajectory and ::updates, each as it is
/// produced: comparison.cpp scores them and writes the method's files from them, so that no row is held until the
/// end. Called on the thread that runs the method, in the order produced (points in time order, epochs in time
/// order); it may throw, which fails the method.
class RowSink {
 public:
  virtual ~RowSink() = default;
  virtual void point(const TrajectoryPoint& p) = 0;
  virtual void update(const UpdateRecord& u) = 0;
};

/// Creates and runs every scenario node in dependency order. `seed` overrides the plan's base seed (Monte Carlo).
/// Throws RuntimeError naming the node on any plugin failure.
/// `bounded` (a user's run: run_comparison() asks for it unless it keeps the rows): every stream is spooled to a
/// file in a fresh folder under the system's temporary folder (TMPDIR), removed with the returned data, so that the
/// memory does not grow with the flight; and a stream that nothing reads once the scenario has run (all but the reference and the methods'
/// IMU, aiding, pose and initial-state channels: e.g. a simulator's observations, which only its solver consumes,
/// and evaluation-only truth) is freed (Stream::release) as soon as its producer and every node consuming it have
/// run. Without it (RowPolicy::kKeep, whose callers may read any stream as a vector) every stream is held.
/// `threads` > 1: nodes that do not read each other run at the same time on that many threads (the calling one
/// included); the streams are the same bits whatever the count. No node starts after one has failed, and of the
/// nodes that failed the first in the plan's order is reported (with one thread: the first that fails).
ScenarioData run_scenario(const RunPlan& plan, const PluginRegistry& registry, bool bounded = false, int threads = 1);

/// Runs one method on recorded streams. Thread-safe with respect to other methods (own plugin instances).
/// `progress` (optional) is set to the fraction done. With `sink`, the rows go to it and are not kept.
MethodResult run_method(const RunPlan& plan, const MethodSpec& method, const ScenarioData& data,
                        const PluginRegistry& registry, std::atomic<double>* progress = nullptr,
                        RowSink* sink = nullptr);

/// Caller: `slvnav validate`, after the scenario ran. Takes `method` through its start as run_method() does (the
/// first IMU sample inside the initial-state channel, the rest segment, the propagator's and the filter's
/// configure / start / initialize, the initial pose and biases from their source) and stops before the first
/// step, so that what run would refuse at the start (bias: reference on a channel without biases, a rest too
/// short) is refused by validate with run's message. Throws RuntimeError / PluginError as run_method() does.
void check_method_start(const RunPlan& plan, const MethodSpec& method, const ScenarioData& data,
                        const PluginRegistry& registry);

/// A pose sample as a trajectory point (velocity zero where the sample carries none): a pose-channel method's
/// estimate, and the reference written beside the estimates (output.cpp).
TrajectoryPoint trajectory_point(const PoseSample& p);
/// trajectory_point() of every sample of a pose stream.
std::vector<TrajectoryPoint> trajectory_of(const Stream& poses);

/// The plan with another base seed (every node seed re-derived).
RunPlan with_seed(const RunPlan& plan, std::uint64_t seed);

/// Pose of a pose stream at time t (linear position/velocity, geodesic attitude); false outside its span.
bool interpolate_pose(const std::vector<PoseSample>& poses, Timestamp t, PoseSample& out);

}  // namespace slvnav::engine
