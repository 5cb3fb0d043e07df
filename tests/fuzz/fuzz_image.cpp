// libFuzzer target: the image reader path, arbitrary bytes -> cv::imdecode as an 8-bit grey image (every codec this
// OpenCV has: PNG, JPEG, BMP, PNM, TIFF, ...) -> the cross-light detector of plugins/cross_light_image, configured
// for that image's size. There is no image-folder source yet; this is what one will do with each file. Bytes that no
// codec takes are read as raw pixels instead ("RAW" + width byte + pixels: image_seeds() in make_image_seeds.cpp),
// so that the fuzzer also reaches the detector's later steps without going through a codec's checksums.
// Each image is detected twice by one detector (the second frame goes through the frame-to-frame tracker) and once
// more on the coarsest pyramid. Besides crashes and sanitizer reports, a detection must be usable, checked here:
// finite pixels, line indices into lines().
#include "fuzz_check.hpp"
#include "fuzz_image_support.hpp"

#include <slvnav_cross_light_image/detector.hpp>

#include <opencv2/imgcodecs.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <vector>

using namespace slvnav;
using namespace slvnav::cross_light_image;

namespace {

void check(const CrossDetector& detector, DetectReason reason, const Detection& d) {
  if (reason != DetectReason::kOk) return;
  const int lines = static_cast<int>(detector.lines().size());
  FUZZ_CHECK(d.p0.allFinite() && d.p1.allFinite() && d.p2.allFinite() && d.origin.allFinite());
  FUZZ_CHECK(d.laser[0] >= 0 && d.laser[0] < lines && d.laser[1] >= 0 && d.laser[1] < lines);
  FUZZ_CHECK(d.segment_line >= 0 && d.segment_line < lines && d.node_line >= 0 && d.node_line < lines);
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // OpenCV refuses images above this many pixels before allocating them (read once, at its first decode): a header
  // may declare any size, and the detector's work grows with the image.
  setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "1048576", 1);
  cv::setNumThreads(0);  // OpenCV's work on this thread: no pool to start per call, and runs repeat exactly
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  GrayImage image;
  const std::vector<std::uint8_t> bytes(data, data + size);
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(bytes, cv::IMREAD_GRAYSCALE);
  } catch (const cv::Exception&) {
    // OpenCV reports some corrupt files by exception (its decoders' own checks): a refused file, as an empty result.
  }
  if (!decoded.empty()) {
    if (!fuzz::to_gray_image(decoded, image)) return 0;
  } else if (!fuzz::raw_image(data, size, image)) {
    return 0;
  }
  cross_light::SensorConfig sensor;
  if (!fuzz::sensor_for(image.width, image.height, sensor)) return 0;
  DetectorSettings settings;
  CrossDetector detector(sensor, settings);
  for (int frame = 0; frame < 2; ++frame) {
    Detection d;
    check(detector, detector.detect(image, d), d);
  }
  settings.pyramid_levels = kMaxPyramidLevels;
  CrossDetector coarse(sensor, settings);
  Detection d;
  check(coarse, coarse.detect(image, d), d);
  return 0;
}
