// Writes the image target's seed corpus (tests/fuzz/corpus/fuzz_image/) and says what the detector makes of each seed:
//   cmake --build build-fuzz --target make_image_seeds && build-fuzz/fuzz/make_image_seeds tests/fuzz/corpus/fuzz_image
// The seeds are small rendered frames of the cross-light sensor (the plugin's renderer, 128 x 96 px, 0.3 m grid, heights
// 1-2 m) as PNG, JPEG and binary PGM, and one in the raw form of fuzz_image_support.hpp; small, so that the fuzzer's
// mutations stay fast. Run it again when the renderer or the raw form changes.
#include "fuzz_image_support.hpp"

#include <slvnav_cross_light_image/detector.hpp>
#include <slvnav_cross_light_image/renderer.hpp>
#include <slvnav/nav_math.hpp>

#include <opencv2/imgcodecs.hpp>

#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

using namespace slvnav;
using namespace slvnav::cross_light_image;

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUTPUT_FOLDER\n", argv[0]);
    return 2;
  }
  const std::string dir = argv[1];
  const int w = 128, h = 96;
  cross_light::SensorConfig sensor;
  if (!fuzz::sensor_for(w, h, sensor)) return 1;
  RenderStyle style;
  style.grid_width_px = 1.5;
  style.laser_width_px = 2.0;
  Renderer renderer(sensor, cross_light::FloorPattern::grid(0.3), style);
  struct Shot {
    const char* name;
    double roll_deg, pitch_deg, yaw_deg, x, y, height;
    const char* ext;
  };
  const Shot shots[] = {{"level_1m", 0, 0, 20, 0.3, 0.4, 1.0, ".png"},
                        {"tilted_1m5", 4, -3, 65, 0.7, 0.2, 1.5, ".jpg"},
                        {"level_2m", 0, 0, -30, 0.5, 0.5, 2.0, ".pgm"},
                        {"level_1m_raw", 0, 0, 20, 0.3, 0.4, 1.0, ".raw"}};
  for (const Shot& s : shots) {
    const Mat3 C_bw = dcm_from_euler(s.roll_deg * kDegToRad, s.pitch_deg * kDegToRad, s.yaw_deg * kDegToRad);
    GrayImage image;
    renderer.render(cross_light::camera_pose_from_body(sensor, C_bw, Vec3(s.x, s.y, s.height)), nullptr, image);
    std::vector<std::uint8_t> bytes;
    if (std::string(s.ext) == ".raw") {
      bytes.assign(fuzz::kRawMagic, fuzz::kRawMagic + 3);
      bytes.push_back(static_cast<std::uint8_t>(w - fuzz::kMinSide));
      bytes.insert(bytes.end(), image.pixels.begin(), image.pixels.end());
    } else {
      const cv::Mat m(h, w, CV_8UC1, image.pixels.data());
      std::vector<int> options;
      if (std::string(s.ext) == ".jpg") options = {cv::IMWRITE_JPEG_QUALITY, 80};
      if (std::string(s.ext) == ".png") options = {cv::IMWRITE_PNG_COMPRESSION, 9};
      cv::imencode(s.ext, m, bytes, options);
    }
    const std::string path = dir + "/" + s.name + s.ext;
    std::ofstream(path, std::ios::binary).write(reinterpret_cast<const char*>(bytes.data()),
                                                static_cast<std::streamsize>(bytes.size()));
    CrossDetector detector(sensor, DetectorSettings{});
    Detection d;
    std::printf("%s: %zu bytes, detector: %s\n", path.c_str(), bytes.size(),
                detect_reason_name(detector.detect(image, d)));
  }
  return 0;
}
