// Monte Carlo shards and their merge (shard.hpp).
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/output_folder.hpp>
#include <slvnav/engine/shard.hpp>
#include <slvnav/engine/streamed_file.hpp>

#include <boost/filesystem.hpp>
#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <limits>
#include <map>
#include <sstream>

namespace slvnav::engine {

namespace fs = boost::filesystem;
using Json = nlohmann::ordered_json;

namespace {

constexpr const char* kFormat = "slvnav_monte_carlo_shard";
constexpr int kFormatVersion = 1;

bool whole_number(const std::string& s, long& out) {
  if (s.empty() || s.size() > 9) return false;
  for (char c : s)
    if (c < '0' || c > '9') return false;
  out = std::strtol(s.c_str(), nullptr, 10);
  return true;
}

// JSON has no NaN or infinity (a diverged method's RMSE can be either): those are written as strings. Finite
// values are written by nlohmann's shortest round-trip form, so they read back to the same bits and the merged
// files equal the single run's.
Json number(double v) {
  if (std::isfinite(v)) return v;
  if (std::isnan(v)) return "nan";
  return v > 0 ? "inf" : "-inf";
}

/// Reads the shard files of one merge, naming file and key in every error.
class Reader {
 public:
  explicit Reader(std::string file) : file_(std::move(file)) {}

  [[noreturn]] void fail(const std::string& key, const std::string& what) const {
    throw RuntimeError(file_ + ": " + (key.empty() ? "" : "key '" + key + "': ") + what);
  }
  const Json& at(const Json& j, const std::string& name, const std::string& key) const {
    if (!j.is_object() || !j.contains(name)) fail(key, "missing");
    return j.at(name);
  }
  double real(const Json& v, const std::string& key) const {
    if (v.is_number()) return v.get<double>();
    if (v.is_string()) {
      const std::string s = v.get<std::string>();
      if (s == "nan") return std::numeric_limits<double>::quiet_NaN();
      if (s == "inf") return std::numeric_limits<double>::infinity();
      if (s == "-inf") return -std::numeric_limits<double>::infinity();
    }
    fail(key, "not a number (" + v.dump() + ")");
  }
  std::int64_t integer(const Json& v, const std::string& key) const {
    if (!v.is_number_integer()) fail(key, "not a whole number (" + v.dump() + ")");
    return v.get<std::int64_t>();
  }
  std::uint64_t unsigned_integer(const Json& v, const std::string& key) const {
    if (!v.is_number_unsigned()) fail(key, "not a non-negative whole number (" + v.dump() + ")");
    return v.get<std::uint64_t>();
  }
  std::string text(const Json& v, const std::string& key) const {
    if (!v.is_string()) fail(key, "not a string (" + v.dump() + ")");
    return v.get<std::string>();
  }
  const Json& array(const Json& v, const std::string& key, std::size_t size = 0) const {
    if (!v.is_array()) fail(key, "not a list");
    if (size > 0 && v.size() != size) fail(key, "has " + std::to_string(v.size()) + " entries, needs " + std::to_string(size));
    return v;
  }

 private:
  std::string file_;
};

struct Shard {
  std::string dir, file;
  std::string config_file, config_hash;
  std::uint64_t seed = 0;
  int runs = 0;
  ShardSpec spec;
  std::vector<std::string> methods;
  MonteCarloResult mc;
};

Shard read_shard(const std::string& dir) {
  Shard s;
  s.dir = dir;
  s.file = (fs::path(dir) / kShardFileName).string();
  Reader r(s.file);
  std::ifstream in(s.file, std::ios::binary);
  if (!in) {
    if (!fs::is_directory(dir)) throw RuntimeError(dir + ": not a folder (slvnav merge takes the shards' output folders)");
    throw RuntimeError(s.file + ": cannot be read (" + (fs::exists(s.file) ? std::strerror(errno) : "no such file") +
                       "): not the output folder of `slvnav compare ... --shard i/M`");
  }
  std::stringstream text;
  text << in.rdbuf();
  Json j;
  try {
    j = Json::parse(text.str());
  } catch (const nlohmann::json::parse_error& e) {
    throw RuntimeError(s.file + ": not valid JSON (" + e.what() + ")");
  }
  if (r.text(r.at(j, "format", "format"), "format") != kFormat) r.fail("format", "not a slvnav Monte Carlo shard");
  if (r.integer(r.at(j, "version", "version"), "version") != kFormatVersion)
    r.fail("version", "version " + r.at(j, "version", "version").dump() + " is not " + std::to_string(kFormatVersion) +
                          " (written by another slvnav)");
  s.config_file = r.text(r.at(j, "config_file", "config_file"), "config_file");
  s.config_hash = r.text(r.at(j, "config_hash", "config_hash"), "config_hash");
  s.seed = r.unsigned_integer(r.at(j, "seed", "seed"), "seed");
  s.runs = static_cast<int>(r.integer(r.at(j, "runs", "runs"), "runs"));
  const Json& shard = r.at(j, "shard", "shard");
  s.spec.index = static_cast<int>(r.integer(r.at(shard, "index", "shard.index"), "shard.index"));
  s.spec.count = static_cast<int>(r.integer(r.at(shard, "count", "shard.count"), "shard.count"));
  if (s.spec.count < 1 || s.spec.index < 0 || s.spec.index >= s.spec.count || s.runs < s.spec.count)
    r.fail("shard", "shard " + std::to_string(s.spec.index) + "/" + std::to_string(s.spec.count) + " of " +
                        std::to_string(s.runs) + " runs is not a valid shard");
  for (const Json& m : r.array(r.at(j, "methods", "methods"), "methods")) s.methods.push_back(r.text(m, "methods"));
  const Json& runs = r.array(r.at(j, "run_results", "run_results"), "run_results");
  for (int k = s.spec.index; k < s.runs; k += s.spec.count) s.mc.run_numbers.push_back(k);
  if (runs.size() != s.mc.run_numbers.size())
    r.fail("run_results", "has " + std::to_string(runs.size()) + " runs; shard " + std::to_string(s.spec.index) + "/" +
                              std::to_string(s.spec.count) + " of " + std::to_string(s.runs) + " has " +
                              std::to_string(s.mc.run_numbers.size()));
  for (std::size_t i = 0; i < runs.size(); ++i) {
    const std::string at = "run_results[" + std::to_string(i) + "]";
    const Json& run = runs[i];
    if (r.integer(r.at(run, "run", at + ".run"), at + ".run") != s.mc.run_numbers[i])
      r.fail(at + ".run", "is " + run.at("run").dump() + ", expected run " + std::to_string(s.mc.run_numbers[i]));
    s.mc.seeds.push_back(r.unsigned_integer(r.at(run, "seed", at + ".seed"), at + ".seed"));
    const Json& methods = r.array(r.at(run, "methods", at + ".methods"), at + ".methods", s.methods.size());
    std::vector<Evaluation> evs;
    std::vector<std::size_t> accepted, formed;
    for (std::size_t m = 0; m < methods.size(); ++m) {
      const std::string mk = at + ".methods[" + std::to_string(m) + "]";
      const Json& mj = methods[m];
      Evaluation ev;
      const Json& stats = r.array(r.at(mj, "stats", mk + ".stats"), mk + ".stats", kNumErrorChannels);
      for (int c = 0; c < kNumErrorChannels; ++c) {
        const std::string ck = mk + ".stats[" + std::to_string(c) + "]";
        const Json& triple = r.array(stats[static_cast<std::size_t>(c)], ck, 3);
        ev.stats[static_cast<std::size_t>(c)] = {r.real(triple[0], ck), r.real(triple[1], ck), r.real(triple[2], ck)};
      }
      ev.mean_nees_att = r.real(r.at(mj, "mean_nees_attitude", mk + ".mean_nees_attitude"), mk + ".mean_nees_attitude");
      ev.mean_nees_pos = r.real(r.at(mj, "mean_nees_position", mk + ".mean_nees_position"), mk + ".mean_nees_position");
      accepted.push_back(static_cast<std::size_t>(r.unsigned_integer(r.at(mj, "accepted", mk + ".accepted"), mk + ".accepted")));
      formed.push_back(static_cast<std::size_t>(r.unsigned_integer(r.at(mj, "formed", mk + ".formed"), mk + ".formed")));
      evs.push_back(std::move(ev));
    }
    s.mc.runs.push_back(std::move(evs));
    s.mc.accepted.push_back(std::move(accepted));
    s.mc.formed.push_back(std::move(formed));
  }
  return s;
}

std::string describe(const Shard& s) {
  return s.config_file + " (configuration " + s.config_hash + ", seed " + std::to_string(s.seed) + ", " +
         std::to_string(s.runs) + " runs in " + std::to_string(s.spec.count) + " shards)";
}

}  // namespace

std::optional<ShardSpec> parse_shard(const std::string& text) {
  const std::size_t slash = text.find('/');
  long i = 0, m = 0;
  if (slash == std::string::npos || !whole_number(text.substr(0, slash), i) || !whole_number(text.substr(slash + 1), m))
    return std::nullopt;
  if (m < 1 || m > 100000 || i >= m) return std::nullopt;
  return ShardSpec{static_cast<int>(i), static_cast<int>(m)};
}

std::string shard_file(const RunPlan& plan, const std::string& config_file, const std::vector<int>& chosen,
                       int n_runs, ShardSpec shard, const MonteCarloResult& mc) {
  Json j;
  j["format"] = kFormat;
  j["version"] = kFormatVersion;
  j["config_file"] = config_file;
  j["config_hash"] = plan.config_hash;
  j["seed"] = plan.seed;
  j["runs"] = n_runs;
  j["shard"] = {{"index", shard.index}, {"count", shard.count}};
  j["methods"] = method_names(plan, chosen);
  Json runs = Json::array();
  for (std::size_t k = 0; k < mc.runs.size(); ++k) {
    Json methods = Json::array();
    for (std::size_t m = 0; m < mc.runs[k].size(); ++m) {
      const Evaluation& ev = mc.runs[k][m];
      Json stats = Json::array();
      for (const ChannelStats& c : ev.stats) stats.push_back({number(c.rmse), number(c.mean), number(c.max_abs)});
      methods.push_back({{"stats", stats},
                         {"mean_nees_attitude", number(ev.mean_nees_att)},
                         {"mean_nees_position", number(ev.mean_nees_pos)},
                         {"accepted", mc.accepted[k][m]},
                         {"formed", mc.formed[k][m]}});
    }
    runs.push_back({{"run", mc.run_numbers[k]}, {"seed", mc.seeds[k]}, {"methods", methods}});
  }
  j["run_results"] = runs;
  return j.dump(1) + "\n";
}

MergedShards read_shards(const std::vector<std::string>& dirs) {
  if (dirs.empty()) throw RuntimeError("slvnav merge needs the output folders of the shards");
  std::vector<Shard> shards;
  for (const std::string& d : dirs) shards.push_back(read_shard(d));
  const Shard& a = shards.front();
  std::map<int, std::size_t> by_index;
  for (std::size_t i = 0; i < shards.size(); ++i) {
    const Shard& s = shards[i];
    if (s.config_hash != a.config_hash || s.seed != a.seed || s.runs != a.runs || s.spec.count != a.spec.count ||
        s.methods != a.methods)
      throw RuntimeError(s.file + ": a shard of " + describe(s) + ", not of " + describe(a) + " as " + a.file +
                         ": shards of one Monte Carlo only");
    const auto [it, inserted] = by_index.emplace(s.spec.index, i);
    if (!inserted)
      throw RuntimeError(s.file + ": shard " + std::to_string(s.spec.index) + "/" + std::to_string(s.spec.count) +
                         " is given twice (also " + shards[it->second].file + ")");
  }
  std::string missing;
  for (int i = 0; i < a.spec.count; ++i)
    if (by_index.count(i) == 0) missing += (missing.empty() ? "" : ", ") + std::to_string(i);
  if (!missing.empty())
    throw RuntimeError("slvnav merge: shard(s) " + missing + " of " + std::to_string(a.spec.count) + " of " +
                       describe(a) + " are missing");
  MergedShards out;
  out.config_file = shards[by_index.at(0)].config_file;
  out.methods = a.methods;
  out.runs = a.runs;
  out.shards = a.spec.count;
  out.first_dir = shards[by_index.at(0)].dir;
  for (int k = 0; k < a.runs; ++k) {
    const Shard& s = shards[by_index.at(k % a.spec.count)];
    const std::size_t at = static_cast<std::size_t>(k / a.spec.count);
    out.mc.run_numbers.push_back(k);
    out.mc.seeds.push_back(s.mc.seeds[at]);
    out.mc.runs.push_back(s.mc.runs[at]);
    out.mc.accepted.push_back(s.mc.accepted[at]);
    out.mc.formed.push_back(s.mc.formed[at]);
  }
  return out;
}

std::string merge_shards(const MergedShards& shards, const std::string& out,
                         const std::function<void(const std::string&)>& before_commit) {
  check_output_target(out);
  StagedFolder folder(out);
  const fs::path from(shards.first_dir);
  // Run 0's outputs, as shard 0 wrote them; its marker and shard.json stay behind (the staged folder has its own
  // marker, and the merged folder is a whole Monte Carlo, not a shard).
  for (fs::recursive_directory_iterator it(from), end; it != end; ++it) {
    const fs::path rel = fs::relative(it->path(), from);
    const std::string name = rel.string();
    if (name == kShardFileName || name == kOutputMarker) continue;
    const fs::path to = folder.path() / rel;
    if (fs::is_directory(it->status())) {
      fs::create_directories(to);
    } else {
      boost::system::error_code ec;
      fs::copy_file(it->path(), to, fs::copy_options::overwrite_existing, ec);
      if (ec) throw RuntimeError("cannot copy " + it->path().string() + " into " + folder.path().string() + ": " + ec.message());
    }
  }
  if (!fs::exists(folder.path() / "summary.json"))
    throw RuntimeError(shards.first_dir + ": shard 0's folder has no summary.json (run 0's outputs)");
  const OutputExtras extras = monte_carlo_files(shards.methods, shards.mc);
  for (const auto& f : extras.files) write_file((folder.path() / f.first).string(), f.second);
  if (before_commit) before_commit(folder.path().string());
  folder.commit();
  return format_monte_carlo_table(shards.methods, shards.mc);
}

}  // namespace slvnav::engine
