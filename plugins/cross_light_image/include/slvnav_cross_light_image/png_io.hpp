// PNG files of camera images: what image_folder reads and what cross_light_renderer's write_folder and the
// detector's Figure 10 overlay write (OpenCV imgcodecs, linked by this plugin only).
//
// Who calls what: ImageFolderSource::generate() calls png_header() on a file's bytes before decoding it (the
// declared size decides whether it is decoded at all: a small file may declare a huge image) and then
// decode_gray_png(); CamFolderWriter and write_figure10() call write_png_file(). Images are slvnav::GrayImage:
// 8-bit grey, row-major, pixel (u, v) at pixels[v * stride + u], u = column (image right), v = row (down).
#pragma once

#include <slvnav/samples.hpp>
#include <slvnav/status.hpp>

#include <cstdint>
#include <string>
#include <string_view>

namespace slvnav::cross_light_image {

/// What a PNG's IHDR chunk declares.
struct PngHeader {
  std::uint32_t width = 0, height = 0;
  int bit_depth = 0;   ///< 1, 2, 4, 8 or 16 bits per sample
  int colour_type = 0; ///< 0 grey, 2 RGB, 3 palette, 4 grey + alpha, 6 RGBA (PNG specification)
};

/// Reads the signature and the IHDR chunk of PNG bytes; false when they are not a PNG.
bool png_header(std::string_view bytes, PngHeader& out);

/// Decodes PNG bytes into an 8-bit grey image, stride = width. Grey PNGs (colour type 0): 8-bit (and 1-4 bit,
/// which OpenCV expands to 8) samples are taken as they are; 16-bit samples v become round(255 v / white_level),
/// clamped to 0-255 (white_level 65535: the full 16-bit range; 4095 for 12-bit data in 16-bit words; 257 v
/// decodes to v exactly, so an 8-bit image widened by 257 round-trips). Colour PNGs (types 2 RGB, 3 palette,
/// 4 grey + alpha, 6 RGBA; 8 or 16 bit) are first made grey at their own depth with OpenCV's BGR2GRAY weights,
/// Y = 0.299 R + 0.587 G + 0.114 B (alpha ignored), then scaled as grey. `was_16bit`: the PNG had 16-bit samples.
/// Errors carry no file name (the caller prefixes its file and row): "is not a PNG file", "cannot be decoded ...".
Status decode_gray_png(std::string_view bytes, double white_level, GrayImage& out, bool& was_16bit);

/// Writes an 8-bit grey image as a PNG (lossless: decode_gray_png() gives the same bytes back). The file is written
/// under a temporary name beside `path` and renamed, so `path` is never a half-written file. Errors name the path.
Status write_png_file(const std::string& path, const GrayImage& image);

/// The same for a 3-channel BGR image (Figure 10 overlays): `bgr` holds height rows of 3 * width bytes.
Status write_bgr_png_file(const std::string& path, int width, int height, const std::uint8_t* bgr);

}  // namespace slvnav::cross_light_image
