// slvnav engine: the per-sample files of the output folder (comparison.hpp lists them), written row by row as the
// rows come, so that no file's text and no row need be held until the end. Callers: comparison.cpp, on the thread
// that runs the method, as it runs (RowPolicy::kWrite); output.cpp's write_outputs() for a result held in memory
// (kKeep) and for the reference. The bytes do not depend on who calls, how the rows are split in time, or the
// thread count. Implemented in output.cpp, beside summary.json and the tables.
#pragma once

#include <slvnav/engine/evaluation.hpp>
#include <slvnav/engine/streamed_file.hpp>

#include "text_format.hpp"

#include <boost/filesystem/path.hpp>

#include <optional>
#include <string>

namespace slvnav::engine {

/// A trajectory as `<stem>.csv` and `<stem>.tum`, in output.frame (RunPlan::output_C_sb); `what` names whose
/// poses they are in the TUM header ("method 'kf'", "the reference 'truth'").
class TrajectoryFiles {
 public:
  TrajectoryFiles(const boost::filesystem::path& stem, const RunPlan& plan, const std::string& what, Timestamp t0);
  void point(const TrajectoryPoint& tp);
  /// Throws RuntimeError naming a file that could not be written.
  void close();

 private:
  const RunPlan& plan_;
  Timestamp t0_;
  StreamedFile csv_, tum_;
  TextBuffer row_;
};

/// One method's folder `dir` (created here): trajectory.csv, trajectory.tum, errors.csv, and updates.csv when the
/// method had aiding epochs.
class MethodFiles {
 public:
  MethodFiles(const boost::filesystem::path& dir, const RunPlan& plan, const std::string& method, Timestamp t0);
  void point(const TrajectoryPoint& tp);  ///< every estimate
  void error(const ErrorSample& e);       ///< every scored estimate (Evaluator::add)
  void update(const UpdateRecord& u);     ///< every aiding epoch; the first creates updates.csv
  /// Throws RuntimeError naming a file that could not be written.
  void close();

 private:
  boost::filesystem::path dir_;
  Timestamp t0_;
  TrajectoryFiles trajectory_;
  StreamedFile errors_;
  std::optional<StreamedFile> updates_;
  TextBuffer row_;
};

/// The reference's reference.csv and reference.tum in `folder` (TrajectoryFiles, in output.frame). Callers:
/// run_comparison's workers beside the methods (RowPolicy::kWrite), write_outputs for a result held in memory.
void write_reference_files(const boost::filesystem::path& folder, const RunPlan& plan, const ScenarioData& scenario);

}  // namespace slvnav::engine
