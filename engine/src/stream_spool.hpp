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

/// Pose at t between consecutive samples a.t <= t <= b.t: a or b where t is theirs, else the linear position,
/// velocity, rates and biases and the geodesic attitude (method_runner.cpp; interpolate_pose and PoseInterpolator).
PoseSample interpolate_between(const PoseSample& a, const PoseSample& b, Timestamp t);

}  // namespace slvnav::engine
