// The Slurm submission of a sharded Monte Carlo (slurm.hpp).
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/slurm.hpp>
#include <slvnav/engine/streamed_file.hpp>

#include <boost/filesystem.hpp>

#include <cctype>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <sys/wait.h>

namespace slvnav::engine {

namespace fs = boost::filesystem;

std::string shell_quote(const std::string& s) {
  std::string out = "'";
  for (char c : s) {
    if (c == '\'') out += "'\\''";
    else out += c;
  }
  return out + "'";
}

namespace {

std::string header(const SlurmRequest& r, const std::string& job, const std::string& log) {
  std::ostringstream os;
  os << "#!/bin/bash\n"
     << "# Written by `slvnav slurm` for " << r.file << " (" << r.seeds << " Monte Carlo runs in " << r.shards
     << " shards); README \"Sharding and Slurm\".\n"
     << "#SBATCH --job-name=" << job << "\n"
     << "#SBATCH --output=" << log << "\n"
     << "#SBATCH --ntasks=1\n";
  if (!r.partition.empty()) os << "#SBATCH --partition=" << r.partition << "\n";
  if (!r.time_limit.empty()) os << "#SBATCH --time=" << r.time_limit << "\n";
  for (const std::string& o : r.sbatch_options) os << "#SBATCH " << o << "\n";
  return os.str();
}

std::string plugin_path_options(const SlurmRequest& r) {
  std::string s;
  for (const std::string& p : r.plugin_paths) s += " --plugin-path " + shell_quote(p);
  return s;
}

/// Runs `command` through the shell; returns its exit status and its output (stdout and stderr).
int run_captured(const std::string& command, std::string& output) {
  FILE* pipe = ::popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  char buf[4096];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof buf, pipe)) > 0) output.append(buf, n);
  const int status = ::pclose(pipe);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

/// The job id from `sbatch --parsable`'s output: its last line, "ID" or "ID;CLUSTER".
std::string job_id(const std::string& output) {
  std::istringstream in(output);
  std::string line, last;
  while (std::getline(in, line))
    if (!line.empty()) last = line;
  const std::string id = last.substr(0, last.find(';'));
  for (char c : id)
    if (c < '0' || c > '9') return "";
  return id;
}

}  // namespace

namespace {

std::string job_name(const SlurmRequest& r) {
  std::string name = "slvnav-" + fs::path(r.file).stem().string();
  for (char& c : name)
    if (!std::isalnum(static_cast<unsigned char>(c)) && c != '-' && c != '_' && c != '.') c = '_';
  return name;
}

}  // namespace

std::string write_array_script(const SlurmRequest& r, const std::string& dir, std::vector<std::string>& shard_dirs) {
  const fs::path work(dir);
  boost::system::error_code ec;
  fs::create_directories(work / "logs", ec);
  if (!ec) fs::remove_all(work / "shards", ec);  // a shard folder of an earlier submission is not ours to merge
  if (!ec) fs::create_directories(work / "shards", ec);
  if (ec) throw RuntimeError(dir + ": cannot make the Slurm work folder: " + ec.message());
  const std::string m = std::to_string(r.shards);
  const std::string script = (work / "shard_array.sbatch").string();
  std::ostringstream array;
  array << header(r, job_name(r), (work / "logs" / "shard_%a.out").string()) << "#SBATCH --array=0-" << r.shards - 1
        << "\n"
        << "#SBATCH --cpus-per-task=" << r.threads << "\n"
        << "set -euo pipefail\n"
        << "cd " << shell_quote(r.cwd) << "\n"
        << "# Task i: the Monte Carlo runs k with k mod " << m << " = i (run 0, the file's own seed, in shard 0).\n"
        << "exec " << shell_quote(r.slvnav) << " compare " << shell_quote(r.file) << " --seeds " << r.seeds
        << " --shard \"${SLURM_ARRAY_TASK_ID}/" << m << "\" --threads " << r.threads << " --quiet"
        << (r.method.empty() ? "" : " --method " + shell_quote(r.method)) << plugin_path_options(r) << " --out "
        << shell_quote((work / "shards").string()) << "/shard_\"${SLURM_ARRAY_TASK_ID}\"\n";
  write_file(script, array.str());
  shard_dirs.clear();
  for (int i = 0; i < r.shards; ++i) shard_dirs.push_back((work / "shards" / ("shard_" + std::to_string(i))).string());
  return script;
}

SlurmScripts write_slurm_jobs(const SlurmRequest& r) {
  const fs::path work(r.work);
  SlurmScripts s;
  std::vector<std::string> shards;
  s.array_script = write_array_script(r, r.work, shards);
  s.merge_script = (work / "merge.sbatch").string();
  std::ostringstream merge;
  merge << header(r, job_name(r) + "-merge", (work / "logs" / "merge.out").string()) << "set -euo pipefail\n"
        << "cd " << shell_quote(r.cwd) << "\n"
        << "exec " << shell_quote(r.slvnav) << " merge";
  for (const std::string& d : shards) merge << " " << shell_quote(d);
  merge << " --out " << shell_quote(r.out) << (r.figures ? " --figures" : "") << "\n";
  write_file(s.merge_script, merge.str());
  s.array_submit = "sbatch --parsable " + shell_quote(s.array_script);
  s.merge_submit = "sbatch --parsable --dependency=afterok:DEPENDENCY " + shell_quote(s.merge_script);
  return s;
}

void run_array_and_wait(const std::string& script, const std::string& log_dir) {
  std::string out;
  const int code = run_captured("sbatch --parsable --wait " + shell_quote(script), out);
  if (code == 0) return;
  std::string logs;
  for (fs::directory_iterator it(log_dir), end; it != end; ++it) {
    std::ifstream in(it->path().string());
    std::string line, last;
    while (std::getline(in, line))
      if (!line.empty()) last = line;
    if (!last.empty()) logs += "\n  " + it->path().filename().string() + ": " + last;
  }
  throw RuntimeError("the array job of " + script + " failed (sbatch exit " + std::to_string(code) + "): " + out +
                     (logs.empty() ? "" : "; the tasks' last log lines:" + logs));
}

std::pair<std::string, std::string> submit_slurm_jobs(const SlurmScripts& s) {
  std::string out;
  if (run_captured(s.array_submit, out) != 0 || job_id(out).empty())
    throw RuntimeError("sbatch refused " + s.array_script + ": " + (out.empty() ? "(no output; is sbatch on PATH?)" : out));
  const std::string array_id = job_id(out);
  std::string merge_cmd = s.merge_submit;
  merge_cmd.replace(merge_cmd.find("DEPENDENCY"), 10, array_id);
  out.clear();
  if (run_captured(merge_cmd, out) != 0 || job_id(out).empty())
    throw RuntimeError("sbatch refused " + s.merge_script + " (the array job " + array_id +
                       " is submitted; cancel it with scancel " + array_id + "): " + out);
  return {array_id, job_id(out)};
}

}  // namespace slvnav::engine
