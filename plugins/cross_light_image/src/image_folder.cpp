// image_folder node: recorded camera images -> GrayImage samples (see image_folder.hpp).
#include <slvnav_cross_light_image/image_folder.hpp>
#include <slvnav_cross_light_image/png_io.hpp>

#include <slvnav_csv_io/euroc_layout.hpp>
#include <slvnav_csv_io/reader_options.hpp>

#include <filesystem>
#include <limits>
#include <system_error>

namespace slvnav::cross_light_image {

namespace fs = std::filesystem;

namespace {
constexpr std::uint32_t kMaxSide = 100000;  // image_width_px / image_height_px's declared maximum (sensor.hpp)
}  // namespace

Status ImageFolderSource::configure(const Params& params) {
  configured_ = false;
  config_ = ImageFolderConfig{};
  config_.format = params.choice<ImageFolderFormat>("format");
  const std::string& path = params.text("path");
  if (config_.format == ImageFolderFormat::kEuroc) {
    // The readers' folder rule (csv_io): the camera folder, mav0 or the sequence; or data.csv itself.
    const std::string camera = params.text("camera");
    if (camera.empty() || camera.find('/') != std::string::npos)
      return Status::error("camera: '" + camera + "' is not a folder name (cam0, cam1)");
    csv_io::DataLocation where;
    if (Status s = csv_io::locate_data_file(path, camera.c_str(), "path", "", where); !s) return s;
    config_.data_file = where.data_file;
  } else {
    std::error_code ec;
    if (fs::is_directory(path, ec))
      return Status::error("path: '" + path + "' is a folder; format timestamps reads a file of timestamps");
    config_.data_file = path;
  }
  std::error_code ec;
  if (!fs::is_regular_file(config_.data_file, ec)) {
    return Status::error("path: " + config_.data_file + ": no such file" +
                         (config_.format == ImageFolderFormat::kEuroc
                              ? " (EuRoC's camera folder holds data.csv, '#timestamp [ns],filename', and data/)"
                              : ""));
  }
  config_.image_dir = params.has("images")
                          ? params.text("images")
                          : (fs::path(config_.data_file).parent_path() / "data").lexically_normal().string();
  if (!fs::is_directory(config_.image_dir, ec))
    return Status::error("images: folder '" + config_.image_dir + "' does not exist");

  csv_io::TableLayout& layout = config_.layout;
  layout.delimiter = csv_io::Delimiter::kComma;
  layout.exact = true;
  layout.time = {0, "timestamp"};
  if (config_.format == ImageFolderFormat::kEuroc) {
    layout.columns = 2;
    layout.texts = {{1, "filename"}};
  } else {
    layout.columns = 1;
  }
  csv_io::read_table_options(params, layout);
  config_.width = static_cast<int>(params.integer("image_width"));
  config_.height = static_cast<int>(params.integer("image_height"));
  config_.white_level = params.real("white_level");
  config_.max_decoded_bytes = static_cast<std::uint64_t>(params.integer("max_decoded_mib")) << 20;
  configured_ = true;
  return Status::ok();
}

Status ImageFolderSource::start(const RunContext& context) {
  if (!configured_) return Status::error("image_folder: start() before a successful configure()");
  reporter_ = context.reporter;
  t_end_ = context.t_end;
  return Status::ok();
}

Status ImageFolderSource::read_image(const csv_io::NumericTable& table, std::size_t i, GrayImage& image,
                                     bool& was_16bit) {
  const std::string row = csv_io::where(config_.data_file, table.lines[i]);
  const std::string name = config_.format == ImageFolderFormat::kEuroc ? table.text(i, 0)
                                                                        : std::to_string(table.t[i]) + ".png";
  // A plain file name: the table must not reach outside its image folder (no '/', no "..").
  if (name.find('/') != std::string::npos || name == "." || name == "..")
    return Status::error(row + "filename '" + name + "' is not a plain file name in " + config_.image_dir);
  const std::string file = (fs::path(config_.image_dir) / name).string();
  std::string bytes;
  // csv_io's reader: regular files only (a FIFO would block), at most SLVNAV_MAX_INPUT_BYTES; messages "<file>: ...".
  if (Status s = csv_io::read_text_file(file, bytes); !s) return Status::error(row + "image " + s.message());
  PngHeader header;
  if (!png_header(bytes, header)) return Status::error(row + "image " + file + " is not a PNG file");
  // The size is judged from the header, before decoding: a small file may declare a huge image.
  const int want_w = config_.width > 0 ? config_.width : first_width_;
  const int want_h = config_.height > 0 ? config_.height : first_height_;
  if (want_w > 0 && (header.width != static_cast<std::uint32_t>(want_w) || header.height != static_cast<std::uint32_t>(want_h))) {
    const std::string against =
        config_.width > 0 ? "image_width_px x image_height_px = " + std::to_string(want_w) + "x" + std::to_string(want_h)
                          : "the first image (line " + std::to_string(first_line_) + ") is " + std::to_string(want_w) +
                                "x" + std::to_string(want_h);
    return Status::error(row + "image " + file + " is " + std::to_string(header.width) + "x" +
                         std::to_string(header.height) + " px; " + against);
  }
  const std::uint64_t bytes_decoded = static_cast<std::uint64_t>(header.width) * header.height;
  if (header.width > kMaxSide || header.height > kMaxSide) {
    return Status::error(row + "image " + file + " declares " + std::to_string(header.width) + "x" +
                         std::to_string(header.height) + " px, more than " + std::to_string(kMaxSide) +
                         " px a side (the camera parameters' limit)");
  }
  if (decoded_bytes_ + bytes_decoded > config_.max_decoded_bytes) {
    return Status::error(row + "image " + file + " (" + std::to_string(header.width) + "x" +
                         std::to_string(header.height) + " px) would take the decoded images beyond max_decoded_mib = " +
                         std::to_string(config_.max_decoded_bytes >> 20) + " MiB (" + std::to_string(i) +
                         " images read); crop with duration_s or raise max_decoded_mib");
  }
  if (Status s = decode_gray_png(bytes, config_.white_level, image, was_16bit); !s)
    return Status::error(row + "image " + file + " " + s.message());
  decoded_bytes_ += bytes_decoded;
  if (first_width_ == 0) {
    first_width_ = image.width;
    first_height_ = image.height;
    first_line_ = table.lines[i];
  }
  image.t = table.t[i];
  return Status::ok();
}

Status ImageFolderSource::generate(Emitter& out) {
  if (reporter_ == nullptr) return Status::error("image_folder: generate() before start()");
  csv_io::NumericTable table;
  if (Status s = csv_io::read_numeric_table(config_.data_file, config_.layout, *reporter_, table); !s) return s;
  decoded_bytes_ = 0;
  first_width_ = first_height_ = 0;
  // The engine crops every stream to duration_s after the earliest sample of all sources, which is at most this
  // file's first timestamp: images after first + t_end are cropped whatever the other sources hold, so they are
  // not decoded (their rows are still checked above).
  const Timestamp first = table.t.front();
  const Timestamp last_kept =
      t_end_ > std::numeric_limits<Timestamp>::max() - first ? std::numeric_limits<Timestamp>::max() : first + t_end_;
  std::int64_t read = 0, sixteen = 0, beyond = 0;
  for (std::size_t i = 0; i < table.rows(); ++i) {
    if (table.t[i] > last_kept) {
      ++beyond;
      continue;
    }
    GrayImage image;
    bool was_16bit = false;
    if (Status s = read_image(table, i, image, was_16bit); !s) return s;
    ++read;
    if (was_16bit) ++sixteen;
    out.emit(0, std::move(image));
  }
  reporter_->count("frames_read", read);
  reporter_->count("frames_16bit", sixteen);
  reporter_->count("frames_after_duration", beyond);
  return Status::ok();
}

}  // namespace slvnav::cross_light_image
