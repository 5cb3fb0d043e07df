// Shared by fuzz_image and make_image_seeds: the image size bounds, the raw-pixel input form and the sensor the
// detector is configured with for an image of a given size.
#pragma once

#include <slvnav/samples.hpp>
#include <slvnav_slv_geometry/sensor.hpp>

#include <opencv2/core.hpp>

#include <cstddef>
#include <cstdint>
#include <cstring>

namespace slvnav::fuzz {

// Sizes the detector is run on: from a few Hough pieces up to the default camera and a little beyond.
inline constexpr int kMinSide = 16;
inline constexpr int kMaxSide = 1024;

// The raw form: "RAW", one byte w (width = kMinSide + w), then the pixels row by row; the height is what the bytes
// fill (a partial last row is dropped).
inline constexpr char kRawMagic[3] = {'R', 'A', 'W'};

inline bool raw_image(const std::uint8_t* data, std::size_t size, GrayImage& image) {
  if (size < 4 || std::memcmp(data, kRawMagic, 3) != 0) return false;
  image.width = kMinSide + data[3];
  image.height = static_cast<int>((size - 4) / static_cast<std::size_t>(image.width));
  if (image.height < kMinSide) return false;
  image.stride = image.width;
  image.pixels.assign(data + 4, data + 4 + static_cast<std::size_t>(image.width) * image.height);
  return true;
}

inline bool to_gray_image(const cv::Mat& m, GrayImage& image) {
  if (m.type() != CV_8UC1 || m.cols < kMinSide || m.rows < kMinSide || m.cols > kMaxSide || m.rows > kMaxSide)
    return false;
  image.width = m.cols;
  image.height = m.rows;
  image.stride = m.cols;
  image.pixels.resize(static_cast<std::size_t>(m.cols) * m.rows);
  for (int r = 0; r < m.rows; ++r) std::memcpy(&image.pixels[static_cast<std::size_t>(r) * m.cols], m.ptr(r), m.cols);
  return true;
}

// Sensor A (docs/math.md §3) with the image's size and the §2.6 pixel gates scaled from its 640 px width, so that a
// small image can pass them as a full-size one does.
inline bool sensor_for(int width, int height, cross_light::SensorConfig& sensor) {
  cross_light::SensorSettings s = cross_light::sensor_a_settings();
  const double scale = width / 640.0;
  s.width = width;
  s.height = height;
  s.gates.min_b_px *= scale;
  s.gates.min_h_px *= scale;
  return static_cast<bool>(cross_light::build_sensor(s, sensor));
}

}  // namespace slvnav::fuzz
