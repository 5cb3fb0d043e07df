// The renderer's EuRoC camera folder (see cam_folder_writer.hpp).
#include <slvnav_cross_light_image/cam_folder_writer.hpp>
#include <slvnav_cross_light_image/png_io.hpp>

#include <slvnav/engine/output_folder.hpp>

#include <charconv>
#include <filesystem>
#include <fstream>
#include <mutex>
#include <set>
#include <stdexcept>

namespace slvnav::cross_light_image {

namespace {

namespace fs = std::filesystem;

// The folders being written by a writer of this process (see the header: one temporary per PID).
std::mutex g_open_mutex;
std::set<std::string> g_open_folders;

std::string number(double v) {
  char buffer[32];
  const auto r = std::to_chars(buffer, buffer + sizeof buffer, v);  // shortest round-trip text, any locale
  return std::string(buffer, r.ptr);
}

std::string absolute_folder(const std::string& dir) {
  fs::path p = fs::absolute(fs::path(dir)).lexically_normal();
  while (p.filename().empty() && p.has_parent_path() && p != p.root_path()) p = p.parent_path();
  return p.string();
}

}  // namespace

Status check_write_folder(const std::string& dir, const std::string& key) {
  try {
    engine::check_output_target(dir, key);
  } catch (const std::exception& e) {
    return Status::error(key + ": " + e.what());
  }
  return Status::ok();
}

struct CamFolderWriter::Impl {
  std::string dir;
  std::unique_ptr<engine::StagedFolder> staged;
  cross_light::SensorConfig sensor;
  double rate_hz = 0.0;
  std::string rows;
  Timestamp last_t = 0;
  bool any = false;

  ~Impl() {
    const std::lock_guard<std::mutex> lock(g_open_mutex);
    g_open_folders.erase(dir);
  }
};

CamFolderWriter::CamFolderWriter() = default;
CamFolderWriter::~CamFolderWriter() = default;

Status CamFolderWriter::open(const std::string& dir, const cross_light::SensorConfig& sensor, double rate_hz) {
  impl_.reset();
  auto impl = std::make_unique<Impl>();
  const std::string folder = absolute_folder(dir);
  {
    const std::lock_guard<std::mutex> lock(g_open_mutex);
    if (!g_open_folders.insert(folder).second) {
      return Status::error("write_folder: '" + dir + "' is being written by another run of this process (Monte "
                           "Carlo runs on threads?); record with one run");
    }
  }
  impl->dir = folder;
  try {
    impl->staged = std::make_unique<engine::StagedFolder>(dir, std::function<void(const std::string&)>{}, true,
                                                          "write_folder");
    fs::create_directory(fs::path(impl->staged->path().string()) / "data");
  } catch (const std::exception& e) {
    return Status::error(std::string("write_folder: ") + e.what());
  }
  impl->sensor = sensor;
  impl->rate_hz = rate_hz;
  impl->rows = "#timestamp [ns],filename\n";
  impl_ = std::move(impl);
  return Status::ok();
}

Status CamFolderWriter::add(const GrayImage& image) {
  if (!impl_) return Status::error("write_folder: add() without open()");
  if (impl_->any && image.t <= impl_->last_t)
    return Status::error("write_folder: frame at " + std::to_string(image.t) + " ns does not follow the previous one");
  const std::string name = std::to_string(image.t) + ".png";
  const fs::path file = fs::path(impl_->staged->path().string()) / "data" / name;
  if (Status s = write_png_file(file.string(), image); !s) return Status::error("write_folder: " + s.message());
  impl_->rows += std::to_string(image.t) + "," + name + "\n";
  impl_->last_t = image.t;
  impl_->any = true;
  return Status::ok();
}

Status CamFolderWriter::commit() {
  if (!impl_) return Status::error("write_folder: commit() without open()");
  const fs::path root(impl_->staged->path().string());
  const cross_light::SensorConfig& s = impl_->sensor;
  const cross_light::CameraIntrinsics& k = s.camera;
  // EuRoC's sensor.yaml, with T_BS = [C_cb, l^b; 0 0 0 1]: camera -> slvnav's body (FLU), not EuRoC's IMU frame.
  std::string yaml = "%YAML:1.0\n";
  yaml += "sensor_type: camera\n";
  yaml += "comment: slvnav cross_light_renderer (T_BS: camera -> slvnav body frame FLU; pixel centres integer)\n";
  yaml += "T_BS:\n  cols: 4\n  rows: 4\n  data: [";
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) yaml += number(s.C_cb(r, c)) + ", ";
    yaml += number(s.lever_arm_b(r)) + ", ";
  }
  yaml += "0, 0, 0, 1]\n";
  yaml += "rate_hz: " + number(impl_->rate_hz) + "\n";
  yaml += "resolution: [" + std::to_string(k.width) + ", " + std::to_string(k.height) + "]\n";
  yaml += "camera_model: pinhole\n";
  yaml += "intrinsics: [" + number(k.fx) + ", " + number(k.fy) + ", " + number(k.u0) + ", " + number(k.v0) + "]\n";
  yaml += "distortion_model: radial-tangential\ndistortion_coefficients: [0, 0, 0, 0]\n";
  for (const auto& [name, text] : {std::pair<const char*, const std::string*>{"data.csv", &impl_->rows},
                                   std::pair<const char*, const std::string*>{"sensor.yaml", &yaml}}) {
    std::ofstream f(root / name, std::ios::binary | std::ios::trunc);
    f << *text;
    f.close();
    if (!f) return Status::error("write_folder: cannot write " + (root / name).string() + " (disk full?)");
  }
  try {
    impl_->staged->commit();
  } catch (const std::exception& e) {
    return Status::error(std::string("write_folder: ") + e.what());
  }
  impl_.reset();
  return Status::ok();
}

void CamFolderWriter::abandon() { impl_.reset(); }

}  // namespace slvnav::cross_light_image
