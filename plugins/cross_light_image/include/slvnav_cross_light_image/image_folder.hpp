// image_folder: a MeasurementSource without inputs that replays recorded camera images on its port "images", the
// same GrayImage samples cross_light_renderer emits, so `image_folder -> cross_light_detector` replaces
// `cross_light_renderer -> cross_light_detector`.
//
// Layouts (`format`):
//   euroc       EuRoC's camera folder: <cam>/data.csv with rows "timestamp [ns],filename" (header
//               "#timestamp [ns],filename") and the PNGs in <cam>/data/. `path` names the camera folder, mav0, the
//               sequence folder or the data.csv itself (csv_io's locate_data_file(), the readers' rule).
//   timestamps  a plain file of integer-nanosecond timestamps, one a line ('#' comments), the image of t being
//               "<t>.png" in the images folder (the layout of ORB-SLAM's EuRoC timestamp lists).
// `images` overrides the PNG folder (default: data/ beside the data or timestamps file).
//
// Lifecycle (engine thread of this node): configure() resolves the files (a missing data.csv or folder is a
// configuration error naming `path`); generate() parses the table with csv_io's reader (rows in strictly
// increasing time: a backwards or repeated timestamp is an error with on_bad_row: error, the default), then reads
// and decodes every image with t <= first t + RunContext::t_end (the later ones the engine would crop anyway) and
// emits it with the row's timestamp, unchanged (the file's own clock, int64 ns). Decoding: png_io.hpp (16-bit
// samples scaled by 255 / white_level). Every error names the data file and its row, and the image file.
#pragma once

#include <slvnav_csv_io/csv_table.hpp>
#include <slvnav_csv_io/reader_options.hpp>

#include <slvnav/plugin.hpp>
#include <slvnav/samples.hpp>

#include <cstdint>
#include <string>

namespace slvnav::cross_light_image {

enum class ImageFolderFormat { kEuroc, kTimestamps };
inline constexpr const char* kImageFolderFormatChoices = "euroc|timestamps";
static_assert(choice_index(kImageFolderFormatChoices, "timestamps") == static_cast<int>(ImageFolderFormat::kTimestamps));

// clang-format off
inline constexpr ParamSpec kImageFolderParams[] = {
  {"path", ParamType::kPath, "", nullptr, kNoMin, kNoMax, 0, nullptr,
   "euroc: the camera folder (cam0), mav0, the sequence folder or data.csv; timestamps: the timestamps file"},
  {"format", ParamType::kChoice, "", "euroc", kNoMin, kNoMax, 0, kImageFolderFormatChoices,
   "euroc: data.csv '#timestamp [ns],filename' + data/*.png; timestamps: one ns timestamp a line, images <t>.png"},
  {"camera", ParamType::kString, "", "cam0", kNoMin, kNoMax, 0, nullptr,
   "euroc: the camera's folder name under mav0 (cam0, cam1), when path names mav0 or the sequence"},
  {"images", ParamType::kPath, "", "", kNoMin, kNoMax, 0, nullptr,
   "folder of the PNG files (default: data/ beside the data.csv or timestamps file)"},
  {"image_width", ParamType::kInt, "px", "0", 0, 100000, 0, nullptr,
   "every image must be this wide; 0 = as wide as the first image"},
  {"image_height", ParamType::kInt, "px", "0", 0, 100000, 0, nullptr,
   "every image must be this high; 0 = as high as the first image"},
  {"white_level", ParamType::kReal, "", "65535", 1, 65535, 0, nullptr,
   "16-bit PNGs: the sample value that becomes 255 (grey = round(255 v / white_level), clamped); 4095 for 12-bit"},
  {"max_decoded_mib", ParamType::kInt, "", "4096", 1, 1.0e6, 0, nullptr,
   "largest total of decoded pixels held (MiB, 1 byte a pixel); the run fails at the image beyond it"},
  {"skip_header_lines", ParamType::kInt, "", "0", 0.0, 1.0e9, 0, nullptr,
   "lines ignored at the top of the data file before '#' comments and data (for headers without '#')"},
  {"on_bad_row", ParamType::kChoice, "", "error", kNoMin, kNoMax, 0, csv_io::kBadRowChoices,
   "a backwards or repeated timestamp: error = fail the run (default); skip = drop the row, count and warn"},
};
// clang-format on
inline constexpr PortDecl kImageFolderOutputs[] = {{"images", SampleKind::kImage}};

/// What configure() derived from the parameters.
struct ImageFolderConfig {
  ImageFolderFormat format = ImageFolderFormat::kEuroc;
  std::string data_file;   ///< data.csv or the timestamps file
  std::string image_dir;   ///< folder of the PNGs
  csv_io::TableLayout layout;
  int width = 0, height = 0;  ///< required size; 0 = the first image's
  double white_level = 65535.0;
  std::uint64_t max_decoded_bytes = 0;
};

class ImageFolderSource final : public MeasurementSource {
 public:
  Status configure(const Params& params) override;
  Status start(const RunContext& context) override;
  /// Reads the table and the images, emits one GrayImage per row on port 0 ("images").
  Status generate(Emitter& out) override;
  const ImageFolderConfig& config() const { return config_; }

 private:
  /// The image of row i: read (regular file, SLVNAV_MAX_INPUT_BYTES), size-checked from its header, decoded.
  Status read_image(const csv_io::NumericTable& table, std::size_t i, GrayImage& image, bool& was_16bit);

  ImageFolderConfig config_;
  bool configured_ = false;
  Reporter* reporter_ = nullptr;
  Timestamp t_end_ = 0;
  std::uint64_t decoded_bytes_ = 0;
  int first_width_ = 0, first_height_ = 0;
  std::int64_t first_line_ = 0;
};

}  // namespace slvnav::cross_light_image
