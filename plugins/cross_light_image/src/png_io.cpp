// PNG reading and writing of camera images (see png_io.hpp).
#include <slvnav_cross_light_image/png_io.hpp>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <system_error>
#include <vector>

#include <unistd.h>

namespace slvnav::cross_light_image {

namespace {

std::uint32_t big_endian_u32(std::string_view b, std::size_t at) {
  return (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at])) << 24) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 1])) << 16) |
         (static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 2])) << 8) |
         static_cast<std::uint32_t>(static_cast<unsigned char>(b[at + 3]));
}

// Encodes with OpenCV into memory, then writes `path.tmp-PID` and renames it over `path` (atomic per file).
Status write_encoded(const std::string& path, const cv::Mat& mat) {
  std::vector<unsigned char> bytes;
  try {
    if (!cv::imencode(".png", mat, bytes)) return Status::error(path + ": cannot encode the image as PNG");
  } catch (const cv::Exception& e) {
    return Status::error(path + ": cannot encode the image as PNG: " + e.what());
  }
  const std::string tmp = path + ".tmp-" + std::to_string(::getpid());
  errno = 0;
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (f == nullptr) {
    return Status::error(path + ": cannot write: " + std::error_code(errno, std::generic_category()).message());
  }
  const bool written = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size();
  const bool closed = std::fclose(f) == 0;
  if (!written || !closed || std::rename(tmp.c_str(), path.c_str()) != 0) {
    const int e = errno;
    std::remove(tmp.c_str());
    return Status::error(path + ": cannot write: " + std::error_code(e, std::generic_category()).message());
  }
  return Status::ok();
}

}  // namespace

bool png_header(std::string_view bytes, PngHeader& out) {
  // 8-byte signature, then the IHDR chunk: length (13), "IHDR", width, height, bit depth, colour type, ...
  static constexpr char kSignature[] = "\x89PNG\r\n\x1a\n";
  if (bytes.size() < 33 || bytes.substr(0, 8) != std::string_view(kSignature, 8) || bytes.substr(12, 4) != "IHDR")
    return false;
  out.width = big_endian_u32(bytes, 16);
  out.height = big_endian_u32(bytes, 20);
  out.bit_depth = static_cast<unsigned char>(bytes[24]);
  out.colour_type = static_cast<unsigned char>(bytes[25]);
  return true;
}

Status decode_gray_png(std::string_view bytes, double white_level, GrayImage& out, bool& was_16bit) {
  PngHeader header;
  if (!png_header(bytes, header)) return Status::error("is not a PNG file (no PNG signature and IHDR chunk)");
  cv::Mat mat;
  try {
    const cv::Mat raw(1, static_cast<int>(bytes.size()), CV_8UC1, const_cast<char*>(bytes.data()));
    mat = cv::imdecode(raw, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    return Status::error(std::string("cannot be decoded as PNG: ") + e.what());
  }
  const int channels = mat.empty() ? 0 : mat.channels();
  if (mat.empty() || channels < 1 || channels > 4 ||
      (mat.depth() != CV_8U && mat.depth() != CV_16U)) {
    return Status::error("cannot be decoded as PNG (a damaged or truncated file?)");
  }
  if (channels != 1) {
    // A colour camera's frame (colour types 2, 3, 4, 6: OpenCV decodes them to BGR or BGRA): grey as OpenCV's
    // BGR2GRAY, Y = 0.299 R + 0.587 G + 0.114 B (fixed point, rounded), at the PNG's own depth; alpha is ignored.
    cv::Mat grey;
    if (channels == 2) cv::extractChannel(mat, grey, 0);  // grey + alpha, should a decoder keep it as two channels
    else cv::cvtColor(mat, grey, channels == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
    mat = grey;
  }
  was_16bit = mat.depth() == CV_16U;
  out.width = mat.cols;
  out.height = mat.rows;
  out.stride = mat.cols;
  out.pixels.resize(static_cast<std::size_t>(mat.cols) * static_cast<std::size_t>(mat.rows));
  cv::Mat view(mat.rows, mat.cols, CV_8UC1, out.pixels.data(), static_cast<std::size_t>(mat.cols));
  if (was_16bit) {
    // round(255 v / white_level), saturated: OpenCV's convertTo rounds to nearest and clamps to 0-255.
    mat.convertTo(view, CV_8U, 255.0 / white_level);
  } else {
    mat.copyTo(view);
  }
  return Status::ok();
}

Status write_png_file(const std::string& path, const GrayImage& image) {
  const cv::Mat mat(image.height, image.width, CV_8UC1, const_cast<std::uint8_t*>(image.pixels.data()),
                    static_cast<std::size_t>(image.stride));
  return write_encoded(path, mat);
}

Status write_bgr_png_file(const std::string& path, int width, int height, const std::uint8_t* bgr) {
  const cv::Mat mat(height, width, CV_8UC3, const_cast<std::uint8_t*>(bgr), static_cast<std::size_t>(3 * width));
  return write_encoded(path, mat);
}

}  // namespace slvnav::cross_light_image
