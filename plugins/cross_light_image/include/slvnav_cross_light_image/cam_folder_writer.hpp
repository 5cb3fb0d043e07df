// The EuRoC camera folder that cross_light_renderer writes when `write_folder` is set (and image_folder reads):
//   DIR/data.csv     "#timestamp [ns],filename", one row per frame, then "<t>.png" (t = the emitted timestamp)
//   DIR/data/<t>.png the 8-bit grey frame, lossless
//   DIR/sensor.yaml  EuRoC's camera description: T_BS (camera -> slvnav body: C_cb, lever arm), rate_hz,
//                    resolution, pinhole intrinsics [fu, fv, cu, cv] (pixel centres integer, sensor.hpp), no distortion
//   DIR/.slvnav-output the engine's marker: slvnav wrote this folder and may replace it
//
// The folder is written like the engine's output folder, with the same code (engine/output_folder.hpp,
// StagedFolder): into `.DIR.tmp-PID` beside DIR, swapped into place in commit(), so DIR holds the previous
// complete recording or the new one, never a half-written one; an existing DIR is replaced only when it holds
// the marker or is empty. Destroyed without commit() (the run failed), the temporary is removed.
//
// Who calls what: CrossLightRendererNode: open() in start(), add() per rendered frame, commit() in finish(),
// the destructor (or abandon()) in stop() and on failure. Not thread-safe; one writer per node. Two writers of the
// same DIR at once in one process (Monte Carlo runs on threads) would share a temporary: open() refuses the second.
#pragma once

#include <slvnav/samples.hpp>
#include <slvnav/status.hpp>
#include <slvnav_slv_geometry/sensor.hpp>

#include <memory>
#include <string>

namespace slvnav::cross_light_image {

/// For configure(), before anything runs: the engine's rules for an output folder (engine::check_output_target():
/// not the root, the working or home folder or one containing them; an existing folder only when it holds the
/// marker or is empty). Errors start with `key`.
Status check_write_folder(const std::string& dir, const std::string& key);

class CamFolderWriter {
 public:
  CamFolderWriter();
  ~CamFolderWriter();
  CamFolderWriter(const CamFolderWriter&) = delete;
  CamFolderWriter& operator=(const CamFolderWriter&) = delete;

  /// Starts a recording into DIR (staged); `sensor` and `rate_hz` go into sensor.yaml at commit().
  Status open(const std::string& dir, const cross_light::SensorConfig& sensor, double rate_hz);
  /// Writes one frame (image.t names it) and remembers its row. Timestamps must increase (the renderer's do).
  Status add(const GrayImage& image);
  /// Writes data.csv and sensor.yaml and swaps the folder into place.
  Status commit();
  /// Removes the temporary (nothing written to DIR).
  void abandon();
  bool is_open() const { return impl_ != nullptr; }

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace slvnav::cross_light_image
