// slvnav SDK: time windows given as a flat list of seconds, [start, end, start, end, ...], a parameter shape that
// several scenario nodes share (pose_degrader's dropout_windows_s, imu_faults/slv_faults' gap_windows_s).
//
// Caller: a plugin's configure(), with its Params (SI: seconds). Each window is [start, end) in nanoseconds, in the
// caller's own time base (e.g. after the node's first input sample); the bounds were checked by the ParamSpec.
#pragma once

#include <slvnav/params.hpp>
#include <slvnav/samples.hpp>
#include <slvnav/status.hpp>

#include <string>
#include <utility>
#include <vector>

namespace slvnav {

using TimeWindows = std::vector<std::pair<Timestamp, Timestamp>>;

/// Reads the optional kRealVector parameter `name` (unit s) into `windows` (cleared first; empty when the parameter
/// has no value). Refuses, naming the YAML key `<name>_s`, an odd number of values and a window that does not end
/// after it starts.
inline Status read_time_windows(const Params& params, const std::string& name, TimeWindows& windows) {
  windows.clear();
  if (!params.has(name)) return Status::ok();
  const std::vector<double>& w = params.reals(name);
  if (w.size() % 2 != 0) {
    return Status::error(name + "_s: expected pairs [start, end, ...], found " + std::to_string(w.size()) + " numbers");
  }
  for (std::size_t i = 0; i + 1 < w.size(); i += 2) {
    if (!(w[i + 1] > w[i])) {
      return Status::error(name + "_s: window " + std::to_string(i / 2) + " [" + std::to_string(w[i]) + ", " +
                           std::to_string(w[i + 1]) + ") s does not end after it starts");
    }
    windows.emplace_back(from_seconds(w[i]), from_seconds(w[i + 1]));
  }
  return Status::ok();
}

}  // namespace slvnav
