// The paper's Figure 10 for one frame: what cross_light_detector saw and found, as one PNG of four panels
// (each the camera image, width x height, the panels 2 x 2):
//   (a) the image;  (b) the raw probabilistic-Hough pieces (cyan);
//   (c) the merged, sub-pixel refined lines over their seen extent (laser s1 / s2 red / magenta, the chosen segment
//       green, the line making its node blue, the others yellow);
//   (d) the features: P0 (laser cross), P1 on s1, P2 on s2, the node O_o, and the segment; or, for a frame without
//       an observation, the reason (detector.hpp DetectReason), e.g. "frames_no_cross".
// Colours and labels are drawn with OpenCV (this plugin's only), anti-aliased, pixel centres integer (sensor.hpp).
//
// Who calls what: CrossLightDetectorNode::consume(), right after CrossDetector::detect() on a frame listed in
// `figure10_frames`, while the detector still holds that frame's pieces and lines.
#pragma once

#include <slvnav_cross_light_image/detector.hpp>

#include <slvnav/samples.hpp>
#include <slvnav/status.hpp>

#include <string>

namespace slvnav::cross_light_image {

/// Writes the overlay of the detector's last detect() on `image` to `path` (PNG). `reason` is what detect()
/// returned, `d` its detection (used when reason is kOk). `title` is printed in panel (a) (the frame and time).
Status write_figure10(const std::string& path, const GrayImage& image, const CrossDetector& detector,
                      DetectReason reason, const Detection& d, const std::string& title);

}  // namespace slvnav::cross_light_image
