// slvnav engine, internal: the spool folder of a bounded scenario run and its files (stream_spool.cpp). Callers:
// run_scenario() (scenario.cpp) makes the folder and one Spool per output port; the Stream owns it.
#pragma once

#include <slvnav/engine/runner.hpp>
#include <slvnav/engine/streamed_file.hpp>

#include <memory>
#include <string>

namespace slvnav::engine {

/// A fresh folder "slvnav-spool-<pid>-XXXX-XXXX-XXXX" under the system's temporary folder ($TMPDIR), removed with its
/// last owner; first removes the spool folders there of processes that have ended (a run killed mid-way). Throws
/// RuntimeError (naming the folder and TMPDIR) when it cannot be made.
class SpoolFolder {
 public:
  SpoolFolder();
  ~SpoolFolder();
  SpoolFolder(const SpoolFolder&) = delete;
  SpoolFolder& operator=(const SpoolFolder&) = delete;
  const std::string& path() const { return path_; }

 private:
  std::string path_;
};

/// One stream's file: records appended while its producer runs (Stream::push), then sealed (flushed and closed)
/// before any StreamReader opens it; the file is removed with the Spool (Stream::release, or the ScenarioData's end).
class Spool {
 public:
  Spool(std::shared_ptr<const SpoolFolder> folder, const std::string& name);
  ~Spool();
  Spool(const Spool&) = delete;
  Spool& operator=(const Spool&) = delete;
  void append(const Sample& s);
  void seal();
  const std::string& path() const { return path_; }

 private:
  std::shared_ptr<const SpoolFolder> folder_;  // outlives the file
  std::string path_;
  StreamedFile out_;
  std::string record_;
  bool sealed_ = false;
};

/// A new spool file `name` in `folder`, open for writing (Stream::push appends, Stream::seal closes it); the file is
/// removed with the Spool.
std::shared_ptr<Spool> make_spool(const std::shared_ptr<const SpoolFolder>& folder, const std::string& name);

/// The steps between consecutive samples of an IMU stream (held or spooled), read in one pass: the median step
/// (median_step's, ns) and the steps longer than `gap_factor` times it (the gaps): how many, and the first of them,
/// its length (ns), the index of the sample that ends it and that sample's time (the stream's clock, ns). Caller:
/// check_imu_gaps (scenario.cpp), on the main thread once the scenario has run.
struct ImuSteps {
  Timestamp median = 0;
  std::size_t gaps = 0;
  std::size_t first_gap = 0;  ///< index of the sample after the first gap (when gaps > 0)
  Timestamp first_gap_step = 0, first_gap_time = 0;
};
ImuSteps imu_steps(const Stream& imu, double gap_factor);

/// Pose at t between consecutive samples a.t <= t <= b.t: a or b where t is theirs, else the linear position,
/// velocity, rates and biases and the geodesic attitude (method_runner.cpp; interpolate_pose and PoseInterpolator).
PoseSample interpolate_between(const PoseSample& a, const PoseSample& b, Timestamp t);

}  // namespace slvnav::engine
