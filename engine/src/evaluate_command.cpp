// `slvnav evaluate` as a configuration (evaluate_command.hpp).
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/evaluate_command.hpp>
#include <slvnav/params.hpp>

#include <boost/filesystem.hpp>

#include <fstream>

namespace slvnav::engine {

namespace fs = boost::filesystem;

namespace {

/// trajectory.csv's header up to its first attitude column (output.cpp writes it).
constexpr const char* kSlvnavCsvHeader = "t_ns,t_s,roll_deg,pitch_deg,heading_deg,east_m,north_m,up_m,";

bool ends_with(const std::string& s, const std::string& tail) {
  return s.size() >= tail.size() && s.compare(s.size() - tail.size(), tail.size(), tail) == 0;
}

/// A YAML double-quoted scalar of `text` (a path may hold any character but a control character).
std::string quoted(const std::string& text, const std::string& what) {
  std::string out = "\"";
  for (const char c : text) {
    if (static_cast<unsigned char>(c) < 0x20) throw RuntimeError(what + ": a control character in '" + text + "'");
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

/// `value` checked to be words and numbers separated by commas, as YAML flow text: "a" or "[a, b]" when `list`.
std::string plain(const std::string& value, const std::string& flag, bool list) {
  std::string items;
  for (const char c : value) {
    const bool word = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '_' ||
                      c == '.' || c == '-' || c == '+';
    if (c == ',' && list) {
      items += ", ";
    } else if (word) {
      items += c;
    } else {
      throw RuntimeError(flag + " '" + value + "': expected " +
                         (list ? "words or numbers separated by commas" : "a word or a number"));
    }
  }
  if (value.empty() || value.front() == ',' || value.back() == ',' || value.find(",,") != std::string::npos)
    throw RuntimeError(flag + " '" + value + "': an empty item");
  return list ? "[" + items + "]" : items;
}

/// One mocap_csv node reading `file` in `format` (kEvaluateFormats).
std::string reader_node(const std::string& name, const std::string& file, std::string format,
                        const std::string& sensor_to_body, const std::string& flag) {
  if (format.empty()) format = guess_trajectory_format(file);
  if (choice_index(kEvaluateFormats, format.c_str()) < 0)
    throw RuntimeError(flag + " '" + format + "': expected one of " + std::string(kEvaluateFormats));
  const std::string path = fs::absolute(fs::path(file)).lexically_normal().string();
  std::string params = "path: " + quoted(path, name + " file");
  if (format == "slvnav_csv") {
    // The columns of trajectory.csv (output.cpp): t_ns, east, north, up, then qw, qx, qy, qz of C_bw.
    params += ", format: generic, columns: 't=0,px=5,py=6,pz=7,qw=11,qx=12,qy=13,qz=14', skip_header_lines: 1";
  } else {
    params += ", format: " + format;
  }
  if (!sensor_to_body.empty())
    params += ", sensor_to_body: " + plain(sensor_to_body, "--" + name + "-sensor-to-body", true);
  return "  " + name + ": {type: mocap_csv, params: {" + params + "}}\n";
}

}  // namespace

std::string guess_trajectory_format(const std::string& file) {
  if (ends_with(file, ".tum") || ends_with(file, ".txt")) return "tum";
  std::ifstream in(file);
  std::string first;
  if (in && std::getline(in, first) && first.rfind(kSlvnavCsvHeader, 0) == 0) return "slvnav_csv";
  if (!in) throw RuntimeError("cannot read '" + file + "'");
  throw RuntimeError("'" + file + "': the format is not known from the file (neither *.tum / *.txt nor slvnav's "
                     "trajectory.csv); give it with --estimate-format / --reference-format (" +
                     std::string(kEvaluateFormats) + ")");
}

std::string evaluate_config_text(const EvaluateRequest& r) {
  std::string metrics;
  auto key = [&](const char* name, const std::string& value, const char* flag, bool list) {
    if (value.empty()) return;
    metrics += std::string(metrics.empty() ? "" : ", ") + name + ": " + plain(value, flag, list);
  };
  key("alignment", r.alignment, "--alignment", true);
  key("align_first_poses", r.align_first_poses, "--align-first-poses", false);
  key("align_first_s", r.align_first_s, "--align-first-s", false);
  key("rpe_lengths_m", r.rpe_lengths_m, "--rpe-lengths-m", true);
  key("rpe_length_fractions", r.rpe_length_fractions, "--rpe-length-fractions", true);
  std::string text =
      "# Written by `slvnav evaluate` (engine/include/slvnav/engine/evaluate_command.hpp); `slvnav compare` on this\n"
      "# file computes the same outputs.\n"
      "schema_version: 1\n"
      "seed: 0\n";
  if (!metrics.empty()) text += "metrics: {" + metrics + "}\n";
  text += "scenario:\n";
  text += reader_node("estimate", r.estimate_file, r.estimate_format, r.estimate_sensor_to_body, "--estimate-format");
  text += reader_node("reference", r.reference_file, r.reference_format, r.reference_sensor_to_body,
                      "--reference-format");
  text += "reference: reference\nmethods:\n  estimate: {pose_channel: estimate}\n";
  return text;
}

}  // namespace slvnav::engine
