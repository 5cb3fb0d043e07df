// The `slvnav` program: run, compare, evaluate, validate, plugins, time-offset, tune, config, figure10.
#include <slvnav/engine/comparison.hpp>
#include <slvnav/engine/effective_config.hpp>
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/evaluate_command.hpp>
#include <slvnav/engine/graph.hpp>
#include <slvnav/engine/output_folder.hpp>
#include <slvnav/engine/streamed_file.hpp>
#include <slvnav/engine/params_check.hpp>
#include <slvnav/engine/plugin_registry.hpp>
#include <slvnav/engine/shard.hpp>
#include <slvnav/engine/slurm.hpp>
#include <slvnav/engine/supervisor.hpp>
#include <slvnav/engine/time_offset.hpp>
#include <slvnav/engine/tune.hpp>

#include <boost/filesystem.hpp>

#include <algorithm>
#include <chrono>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <iostream>
#include <malloc.h>
#include <optional>
#include <spawn.h>
#include <string>
#include <sys/wait.h>
#include <thread>
#include <unistd.h>
#include <vector>

namespace fs = boost::filesystem;
using namespace slvnav;
using namespace slvnav::engine;

namespace {

const char* kUsage = R"(slvnav - IMU + cross-structured-light navigation engine

Usage:
  slvnav compare FILE [options]   run the scenario once and every method of FILE on it; print the tables
  slvnav run FILE [options]       run one method (the only one, or --method NAME)
  slvnav evaluate ESTIMATE REFERENCE [options]
                                  score a trajectory file against a reference file: ATE and RPE (and the
                                  per-axis errors) into an output folder like compare's (default
                                  results/evaluate_<ESTIMATE name>), with the generated evaluate.yaml
  slvnav validate FILE [--dry-run]
                                  check FILE against the manifests of the plugins it needs, running no plugin
                                  code beyond loading them; --dry-run also configures every node, runs the
                                  scenario once (file readers check their data) and takes every method through
                                  its start (initial state, biases, rest segment)
  slvnav tune FILE [options]      tune the parameters of FILE's `tune:` block (its method, parameters, objective,
                                  seeds, optimiser; README "Tuning"): tuned.yaml (the tuned method), tune.json,
                                  landscape.csv into the output folder (default results/<FILE name>_tune)
  slvnav merge SHARD_DIR... [--out DIR] [--figures]
                                  combine the output folders of a sharded Monte Carlo (compare --seeds N
                                  --shard i/M, every i once) into the folder compare --seeds N writes, byte for
                                  byte (default --out results/<FILE name>, FILE as the shards name it)
  slvnav slurm FILE --seeds N --shards M [--partition P] [--time T] [--sbatch-option O]... [--print]
                                  run compare FILE --seeds N on a Slurm cluster: the M shards as one job array,
                                  their merge as a job that waits for it (scripts and shards in <out>_slurm/);
                                  --print writes the scripts and prints the sbatch commands without submitting
  slvnav config FILE              print FILE as the engine reads it: includes, anchors and inherits: merged,
                                  every default filled in, paths absolute, each value with its origin
                                  (file:line:col or default); checked as validate checks the configuration
  slvnav figure10 FILE --frame K [--out DIR]
                                  draw the paper's Figure 10 (image, Hough pieces, merged lines, features) for
                                  frame K (0-based) of FILE's cross_light_detector into DIR/figure10_frame<K>.png
                                  (default DIR: results/<FILE name>_figure10); runs only the detector and the
                                  scenario nodes it depends on, up to frame K, and no method
  slvnav plugins [TYPE | --all]   list the available plugin types (one line each, by role), one type with its
                                  ports and parameters, or (--all) every type with its parameters
  slvnav plugins --write-index DIR
                                  write DIR/slvnav_plugins.index (the build and the install do): later runs load
                                  from DIR only the libraries whose types their file names
  slvnav time-offset FILE [--pose CHANNEL] [--imu CHANNEL] [--range S] [--interval S] [--fixed-frames]
                                  run the scenario of FILE and estimate the constant time offset of a pose
                                  channel (default: the reference) against an IMU channel (default: the only
                                  one, or the first method's), with its uncertainty
  slvnav --help | --version

Options:
  --out DIR          output folder (default: results/<FILE name without .yaml>); an existing one is replaced only
                     when slvnav wrote it (it holds .slvnav-output) or it is empty
  --frame K          with figure10: the frame to draw (0-based index of the images the detector receives)
  --method NAME      with run: the method to run; with compare: only this method of the file (a tune's
                     evaluation on a cluster runs so)
  --threads N        methods run in parallel on N threads (default: all cores; with tune: the seeds of each
                     evaluation); results do not depend on N
  --plugin-path DIR  search DIR for plugins first (repeatable; also SLVNAV_PLUGIN_PATH)
  --seeds N          with compare: Monte Carlo over N seeds derived from the file's seed (run 0 = the file's
                     seed); adds montecarlo.txt/.json/_runs.csv (median and spread) to the output folder;
                     montecarlo_runs.csv lists each run's seed
  --slurm            with tune: each evaluation's seeds as one Slurm job array (sbatch --wait; --shards M
                     tasks, default one per seed; --partition, --time, --sbatch-option as for slurm), the
                     search in this process; the same outputs as without
  --shard i/M        with --seeds N: run only the runs k with k mod M = i (0 <= i < M <= N) and write shard.json
                     (and, for shard 0, run 0's outputs) for slvnav merge
  --run K            with --seeds N: re-run Monte Carlo run K (0 <= K < N) alone, as a plain compare with that
                     run's seed (the same outputs as a copy of FILE with `seed:` set to it); prints the seed
  --figures          draw the PNG figures into <out>/figures (needs /usr/bin/python3 with matplotlib)
  --dry-run          with validate: configure every plugin and run the scenario once as well
  --plugin-timeout S one plugin call (configure, generate, ...) that has not returned after S seconds is a hang:
                     the command is stopped and the call named (default 600; 0 = no limit)
  --no-supervisor    run plugin code in this process instead of a supervised child (for a debugger): a plugin
                     that crashes, exits or hangs then takes slvnav with it, unnamed
  --quiet            no progress bar and no tables on stdout
  --pose, --imu      with time-offset: the channels to compare (node or node.port)
  --range S          with time-offset: search the offset in [-S, S] seconds (default 0.5)
  --interval S       with time-offset: pose interval for the attitude rate, whole pose steps (default 0.05)
  --fixed-frames     with time-offset: assume both body frames equal instead of fitting their rotation
  --estimate-format F, --reference-format F
                     with evaluate: tum|slvnav_csv|euroc_gt|vicon0|vicon2gt (default: tum for *.tum / *.txt,
                     slvnav_csv for a compare's trajectory.csv)
  --estimate-sensor-to-body L, --reference-sensor-to-body L
                     with evaluate: the file's body frame, 9 comma-separated numbers (row-major C_sb, as
                     mocap_csv's sensor_to_body; default identity)
  --alignment L      with evaluate: the ATE alignments, comma-separated: none, first_pose, posyaw, se3, sim3
                     (default none,posyaw,se3; the first is the headline)
  --align-first-poses N, --align-first-s S, --rpe-lengths-m L, --rpe-length-fractions L
                     with evaluate: the other keys of a configuration's `metrics:` block (README, "Trajectory
                     metrics"): the alignment window (0 = all) and the RPE lengths (default 0.1,...,0.5 of the path)

Environment: SLVNAV_PLUGIN_PATH (plugin folders, ':'-separated), SLVNAV_MAX_YAML_BYTES (largest configuration
file, default 16777216), SLVNAV_MAX_YAML_NODES (values of a configuration with its aliases expanded, default
1000000), SLVNAV_PLOT_SCRIPT (the figures script).

Exit codes: 0 ok, 1 runtime failure, 2 invalid configuration, 3 plugin load failure, 4 a plugin crashed, ended
the process or hung (the message names the library, type, node and call).
)";

struct Options {
  std::string command;
  std::string file;
  std::string out;
  std::string method;
  std::string type;
  std::string write_index;  ///< plugins --write-index DIR
  int threads = 0;
  int seeds = 0;
  int run = -1;  ///< --run K: the Monte Carlo run to re-run alone (-1 = none)
  std::optional<ShardSpec> shard;  ///< compare --shard i/M
  std::vector<std::string> merge_dirs;  ///< merge SHARD_DIR...
  SlurmRequest slurm;                   ///< slurm: --shards, --partition, --time, --sbatch-option
  bool print_only = false;              ///< slurm --print
  bool slurm_tune = false;              ///< tune --slurm
  bool threads_given = false;
  long long frame = -1;  ///< figure10 --frame K (-1 = not given)
  bool quiet = false;
  bool all = false;  ///< plugins --all: every type with its parameters
  bool figures = false;
  std::string pose_channel, imu_channel;  ///< time-offset
  EvaluateRequest evaluate;               ///< evaluate: the files and the flags' text
  double range_s = 0.5, interval_s = 0.05;
  bool fixed_frames = false;
  std::vector<std::string> plugin_paths;
  bool dry_run = false;  ///< validate --dry-run
  double plugin_timeout_s = kDefaultPluginTimeoutS;
  bool plugin_timeout_given = false;
  bool supervised = true;
};

[[noreturn]] void usage_error(const std::string& msg) {
  std::cerr << "slvnav: " << msg << "\n(see slvnav --help)\n";
  std::exit(kExitConfig);
}

Options parse_args(int argc, char** argv) {
  Options o;
  std::vector<std::string> positional;
  std::vector<std::string> time_offset_options, evaluate_options, slurm_options;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&](const char* name) -> std::string {
      if (i + 1 >= argc) usage_error(std::string(name) + " needs a value");
      return argv[++i];
    };
    if (a == "--help" || a == "-h") {
      std::cout << kUsage;
      std::exit(kExitOk);
    } else if (a == "--version") {
      std::cout << "slvnav " << SLVNAV_VERSION << " (SDK ABI " << SLVNAV_ABI_VERSION << ", " << SLVNAV_BUILD_FINGERPRINT << ")\n";
      std::exit(kExitOk);
    } else if (a == "--out") {
      o.out = value("--out");
    } else if (a == "--method") {
      o.method = value("--method");
    } else if (a == "--threads") {
      const std::string v = value("--threads");
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || n < 1 || n > 256) usage_error("--threads needs a whole number from 1 to 256, got '" + v + "'");
      o.threads = static_cast<int>(n);
    } else if (a == "--seeds") {
      const std::string v = value("--seeds");
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || n < 1 || n > 100000) usage_error("--seeds needs a whole number from 1 to 100000, got '" + v + "'");
      o.seeds = static_cast<int>(n);
    } else if (a == "--run") {
      const std::string v = value("--run");
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || n < 0 || n >= 100000) usage_error("--run needs a whole number from 0 to 99999, got '" + v + "'");
      o.run = static_cast<int>(n);
    } else if (a == "--shard") {
      const std::string v = value("--shard");
      o.shard = parse_shard(v);
      if (!o.shard) usage_error("--shard needs i/M, whole numbers with 0 <= i < M <= 100000, got '" + v + "'");
    } else if (a == "--shards") {
      const std::string v = value("--shards");
      char* end = nullptr;
      const long n = std::strtol(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || n < 1 || n > 100000) usage_error("--shards needs a whole number from 1 to 100000, got '" + v + "'");
      o.slurm.shards = static_cast<int>(n);
      slurm_options.push_back(a);
    } else if (a == "--partition" || a == "--time" || a == "--sbatch-option") {
      const std::string v = value(a.c_str());
      if (v.empty() || v.find('\n') != std::string::npos) usage_error(a + " needs a value on one line");
      if (a == "--partition") o.slurm.partition = v;
      else if (a == "--time") o.slurm.time_limit = v;
      else o.slurm.sbatch_options.push_back(v);
      slurm_options.push_back(a);
    } else if (a == "--slurm") {
      o.slurm_tune = true;
    } else if (a == "--print") {
      o.print_only = true;
      slurm_options.push_back(a);
    } else if (a == "--frame") {
      const std::string v = value("--frame");
      char* end = nullptr;
      errno = 0;
      const long long n = std::strtoll(v.c_str(), &end, 10);
      if (end == v.c_str() || *end != '\0' || errno != 0 || n < 0 || n > 1000000000)
        usage_error("--frame needs a whole number from 0 to 1000000000, got '" + v + "'");
      o.frame = n;
    } else if (a == "--pose") {
      o.pose_channel = value("--pose");
    } else if (a == "--imu") {
      o.imu_channel = value("--imu");
    } else if (a == "--range" || a == "--interval") {
      const std::string v = value(a.c_str());
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(x > 0.0) || !(x <= 10.0))
        usage_error(a + " needs a number of seconds in (0, 10], got '" + v + "'");
      (a == "--range" ? o.range_s : o.interval_s) = x;
      time_offset_options.push_back(a);
    } else if (a == "--fixed-frames") {
      o.fixed_frames = true;
      time_offset_options.push_back(a);
    } else if (a == "--estimate-format" || a == "--reference-format" || a == "--estimate-sensor-to-body" ||
               a == "--reference-sensor-to-body" || a == "--alignment" || a == "--align-first-poses" ||
               a == "--align-first-s" || a == "--rpe-lengths-m" || a == "--rpe-length-fractions") {
      EvaluateRequest& e = o.evaluate;
      std::string* field = a == "--estimate-format"            ? &e.estimate_format
                           : a == "--reference-format"         ? &e.reference_format
                           : a == "--estimate-sensor-to-body"  ? &e.estimate_sensor_to_body
                           : a == "--reference-sensor-to-body" ? &e.reference_sensor_to_body
                           : a == "--alignment"                ? &e.alignment
                           : a == "--align-first-poses"        ? &e.align_first_poses
                           : a == "--align-first-s"            ? &e.align_first_s
                           : a == "--rpe-lengths-m"            ? &e.rpe_lengths_m
                                                               : &e.rpe_length_fractions;
      *field = value(a.c_str());
      evaluate_options.push_back(a);
    } else if (a == "--figures") {
      o.figures = true;
    } else if (a == "--dry-run") {
      o.dry_run = true;
    } else if (a == "--no-supervisor") {
      o.supervised = false;
    } else if (a == "--plugin-timeout") {
      const std::string v = value("--plugin-timeout");
      char* end = nullptr;
      const double x = std::strtod(v.c_str(), &end);
      if (end == v.c_str() || *end != '\0' || !(x >= 0.0) || !(x <= 1e6))
        usage_error("--plugin-timeout needs a number of seconds from 0 (no limit) to 1000000, got '" + v + "'");
      o.plugin_timeout_s = x;
      o.plugin_timeout_given = true;
    } else if (a == "--write-index") {
      o.write_index = value("--write-index");
    } else if (a == "--plugin-path") {
      o.plugin_paths.push_back(value("--plugin-path"));
    } else if (a == "--all") {
      o.all = true;
    } else if (a == "--quiet" || a == "-q") {
      o.quiet = true;
    } else if (!a.empty() && a[0] == '-') {
      usage_error("unknown option '" + a + "'");
    } else {
      positional.push_back(a);
    }
  }
  if (positional.empty()) usage_error("no command given");
  o.command = positional[0];
  const bool needs_file =
      o.command == "run" || o.command == "compare" || o.command == "validate" || o.command == "time-offset" ||
      o.command == "config" || o.command == "tune" || o.command == "slurm" || o.command == "figure10";
  if (needs_file) {
    if (positional.size() != 2) usage_error(o.command + " needs exactly one FILE");
    o.file = positional[1];
  } else if (o.command == "evaluate") {
    if (positional.size() != 3) usage_error("evaluate needs an ESTIMATE file and a REFERENCE file");
    o.evaluate.estimate_file = positional[1];
    o.evaluate.reference_file = positional[2];
    o.file = "evaluate";  // names the command line in "slvnav: evaluate: N problem(s)"
  } else if (o.command == "merge") {
    if (positional.size() < 2) usage_error("merge needs the output folders of the shards (compare --seeds N --shard i/M)");
    o.merge_dirs.assign(positional.begin() + 1, positional.end());
    o.file = "merge";
  } else if (o.command == "plugins") {
    if (positional.size() > 2) usage_error("plugins takes at most one TYPE");
    if (positional.size() == 2) o.type = positional[1];
  } else {
    usage_error("unknown command '" + o.command + "'");
  }
  if (!o.method.empty() && o.command != "run" && o.command != "compare") usage_error("--method goes with run or compare");
  if (o.command == "figure10" && o.frame < 0) usage_error("figure10 needs --frame K (the frame to draw)");
  if (o.frame >= 0 && o.command != "figure10") usage_error("--frame goes with figure10");
  if (o.all && (o.command != "plugins" || !o.type.empty())) usage_error("--all goes with plugins, without a TYPE");
  if (o.dry_run && o.command != "validate") usage_error("--dry-run goes with validate");
  // Only the supervisor watches the time: without it the limit would be silently ignored.
  if (o.plugin_timeout_given && !o.supervised) usage_error("--plugin-timeout does not go with --no-supervisor");
  if (!o.write_index.empty() && (o.command != "plugins" || !o.type.empty()))
    usage_error("--write-index DIR goes with plugins, without a TYPE");
  if (o.command != "time-offset") {
    if (!o.pose_channel.empty()) time_offset_options.push_back("--pose");
    if (!o.imu_channel.empty()) time_offset_options.push_back("--imu");
    if (!time_offset_options.empty()) usage_error(time_offset_options.front() + " goes with time-offset");
  }
  if (o.command != "evaluate" && !evaluate_options.empty()) usage_error(evaluate_options.front() + " goes with evaluate");
  if (o.seeds > 0 && o.command != "compare" && o.command != "slurm") usage_error("--seeds goes with compare (or slurm)");
  if (o.slurm_tune && o.command != "tune") usage_error("--slurm goes with tune (a Monte Carlo: slvnav slurm FILE)");
  if (!slurm_options.empty() && o.command != "slurm" && !(o.command == "tune" && o.slurm_tune))
    usage_error(slurm_options.front() + " goes with slurm (or tune --slurm)");
  if (o.slurm_tune && o.print_only) usage_error("--print goes with slurm");
  if (o.command == "slurm" && (o.seeds == 0 || o.slurm.shards == 0))
    usage_error("slurm needs --seeds N and --shards M (the Monte Carlo and its number of array tasks)");
  if (o.command == "slurm" && o.slurm.shards > o.seeds)
    usage_error("--shards " + std::to_string(o.slurm.shards) + " is more than the " + std::to_string(o.seeds) +
                " runs of --seeds " + std::to_string(o.seeds) + ": a shard would have no run");
  if (o.shard) {
    if (o.command != "compare" || o.seeds == 0) usage_error("--shard i/M goes with compare --seeds N");
    if (o.run >= 0) usage_error("--shard does not go with --run (a re-run is one run)");
    if (o.shard->count > o.seeds)
      usage_error("--shard " + std::to_string(o.shard->index) + "/" + std::to_string(o.shard->count) + ": M is more than the " +
                  std::to_string(o.seeds) + " runs of --seeds " + std::to_string(o.seeds) + ": a shard would have no run");
  }
  if (o.run >= 0 && o.seeds == 0) usage_error("--run K goes with --seeds N (the Monte Carlo whose run K to re-run)");
  if (o.run >= o.seeds)
    usage_error("--run " + std::to_string(o.run) + " is out of range: with --seeds " + std::to_string(o.seeds) +
                " the runs are 0 to " + std::to_string(o.seeds - 1));
  o.threads_given = o.threads > 0;
  if (o.threads == 0) o.threads = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  return o;
}

PluginRegistry make_registry(const Options& o) {
  PluginRegistry reg;
  for (const auto& p : o.plugin_paths) reg.add_search_path(p);
  reg.add_default_search_paths();
  return reg;
}

/// Prints a node's or method's warnings: each distinct message once (at most three), then how many there were.
void print_reports(const std::string& who, const Report& r) {
  std::vector<std::string> shown;
  for (const auto& w : r.warnings) {
    if (std::find(shown.begin(), shown.end(), w) != shown.end()) continue;
    if (shown.size() == 3) break;
    shown.push_back(w);
    std::cerr << "warning: " << who << ": " << w << "\n";
  }
  if (r.warnings_total > static_cast<std::int64_t>(shown.size()))
    std::cerr << "warning: " << who << ": " << r.warnings_total << " warnings in all (summary.json lists the first "
              << r.warnings.size() << ")\n";
}

/// The plotting script: next to an installed program (<prefix>/share/slvnav), else the source tree's copy.
std::string plot_script() {
  if (const char* env = std::getenv("SLVNAV_PLOT_SCRIPT")) return env;
  const fs::path installed = fs::path(executable_dir()).parent_path() / "share" / "slvnav" / "slvnav_plot.py";
  if (fs::exists(installed)) return installed.string();
  return SLVNAV_SOURCE_SCRIPT_DIR "/slvnav_plot.py";
}

/// Draws the figures into <dir>/figures with Debian's python3 and matplotlib; failure is a runtime error.
/// The script is started without a shell, from an argument vector: a folder or file name is never a command.
void draw_figures(const std::string& dir) {
  const std::string script = plot_script();
  const std::string python = "/usr/bin/python3";
  if (!fs::exists(python) || !fs::exists(script))
    throw RuntimeError("--figures needs " + python + " and the script '" + script +
                       "' (install python3-matplotlib, or drop --figures)");
  const std::string what = python + " " + script + " " + dir;
  // The script lists the files it wrote on stdout (temporary paths here): keep only its messages on stderr.
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  std::vector<std::string> args = {python, script, dir};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = ::posix_spawn(&pid, python.c_str(), &actions, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (rc != 0)
    throw RuntimeError("drawing the figures failed: cannot start " + what + ": " + std::strerror(rc) +
                       "; the output folder was not written");
  int status = 0;
  while (::waitpid(pid, &status, 0) == -1) {
    if (errno != EINTR)
      throw RuntimeError("drawing the figures failed: waiting for " + what + ": " + std::strerror(errno) +
                         "; the output folder was not written");
  }
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  const std::string how = WIFEXITED(status) ? "exited with status " + std::to_string(WEXITSTATUS(status))
                          : WIFSIGNALED(status) ? "was killed by signal " + std::to_string(WTERMSIG(status)) + " (" +
                                                      strsignal(WTERMSIG(status)) + ")"
                                                : "ended abnormally";
  throw RuntimeError("drawing the figures failed (" + what + " " + how + "); the output folder was not written");
}

/// Throws RuntimeError when the output folder could not be created or replaced.
void check_output_writable(const std::string& out) {
  check_output_target(out);
  fs::path p = fs::absolute(fs::path(out)).lexically_normal();
  fs::path parent = p.parent_path();
  while (!parent.empty() && !fs::exists(parent)) parent = parent.parent_path();  // the first folder that exists
  // Probe by creating a folder: access(W_OK) says yes to root even where nothing can be created (/proc).
  const fs::path probe = parent / (".slvnav-probe-" + std::to_string(::getpid()));
  boost::system::error_code ec;
  if (parent.empty() || !fs::create_directory(probe, ec) || ec)
    throw RuntimeError("cannot write the output folder '" + p.string() + "': '" + parent.string() +
                       "' is not writable" + (ec ? " (" + ec.message() + ")" : ""));
  fs::remove(probe, ec);
}

/// A type's parameters for `slvnav plugins`, one a line; those it accepts without effect (kInertForThisType) apart.
std::string parameter_lines(const PluginType& t, const std::string& indent) {
  std::string active, inert;
  for (std::size_t i = 0; i < t.param_count(); ++i) {
    const ParamSpec& p = t.params()[i];
    ((p.flags & kInertForThisType) ? inert : active) += indent + describe_param(p) + "\n";
  }
  if (!inert.empty())
    active += indent.substr(0, indent.size() - 2) + "accepted, so that methods can inherit a sibling type's settings, "
                                                     "but without effect on " + t.type_name + ":\n" + inert;
  return active;
}

int cmd_plugins(const Options& o) {
  if (!o.write_index.empty()) {
    write_plugin_index(o.write_index);
    if (!o.quiet) std::cout << "wrote " << (fs::path(o.write_index) / kPluginIndexFile).string() << "\n";
    return kExitOk;
  }
  PluginRegistry reg = make_registry(o);
  reg.load();
  for (const auto& e : reg.errors()) std::cerr << "plugin error: " << e << "\n";
  if (!o.type.empty()) {
    const PluginType* t = reg.find(o.type);
    if (t == nullptr) {
      std::vector<std::string> names;
      for (const auto* x : reg.types()) names.push_back(x->type_name);
      const std::string hint = closest_match(o.type, names);
      std::cerr << "slvnav: no plugin type '" << o.type << "'" << (hint.empty() ? "" : "; did you mean '" + hint + "'?") << "\n";
      return reg.errors().empty() ? kExitConfig : kExitPluginLoad;
    }
    std::cout << t->type_name << " (" << role_name(t->role) << ", " << t->library->name << " " << t->library->version
              << ")\n  " << t->summary << "\n  library: " << t->library->path << "\n";
    for (std::size_t i = 0; i < t->input_count(); ++i)
      std::cout << "  input  " << t->input(i).name << ": " << kind_name(t->input(i).kind) << "\n";
    for (std::size_t i = 0; i < t->output_count(); ++i)
      std::cout << "  output " << t->output(i).name << ": " << kind_name(t->output(i).kind) << "\n";
    std::cout << "  parameters:\n" << parameter_lines(*t, "    ");
    return reg.errors().empty() ? kExitOk : kExitPluginLoad;
  }
  std::cout << "search path:\n";
  for (const auto& p : reg.search_paths()) std::cout << "  " << p << "\n";
  if (o.all) {
    for (const PluginType* t : reg.types()) {
      std::cout << "\n" << t->type_name << " (" << role_name(t->role) << ", " << t->library->name << " "
                << t->library->version << "): " << t->summary << "\n"
                << parameter_lines(*t, "    ");
    }
    return reg.errors().empty() ? kExitOk : kExitPluginLoad;
  }
  // One line per type, by role: what a user picks from; the parameters are one command away.
  std::size_t width = 0;
  for (const PluginType* t : reg.types()) width = std::max(width, t->type_name.size());
  for (Role role : {Role::kSource, Role::kPropagator, Role::kFilter, Role::kMeasurementModel}) {
    std::vector<const PluginType*> of_role;
    for (const PluginType* t : reg.types())
      if (t->role == role) of_role.push_back(t);
    if (of_role.empty()) continue;
    std::cout << "\n" << role_name(role) << "s:\n";
    for (const PluginType* t : of_role)
      std::cout << "  " << t->type_name << std::string(width + 2 - t->type_name.size(), ' ') << t->summary << " ["
                << t->library->name << "]\n";
  }
  std::cout << "\nslvnav plugins TYPE: one type's ports and parameters; slvnav plugins --all: every type's "
               "parameters\n";
  return reg.errors().empty() ? kExitOk : kExitPluginLoad;
}

/// `slvnav time-offset FILE`: the scenario once, then the offset between two of its channels (time_offset.hpp).
int cmd_config(const Options& o) {
  PluginRegistry reg = make_registry(o);
  build_plan(o.file, reg);  // a file the engine refuses has no effective form: the same errors as validate
  Diagnostics diag;
  const ConfigNode root = load_config_file(o.file, diag);
  if (!diag.empty()) throw ConfigError(diag);
  std::cout << effective_config_yaml(
      effective_config(root, reg, fs::path(o.file).parent_path().string()),
      "slvnav config " + o.file + " (slvnav " + std::string(SLVNAV_VERSION) + ")\n"
      "includes, YAML anchors and merge keys, and inherits: merged; every declared default filled in; paths\n"
      "absolute. After each value its origin: file:line:col where it is written, or default.");
  return kExitOk;
}

int cmd_time_offset(const Options& o) {
  PluginRegistry reg = make_registry(o);
  const RunPlan plan = build_plan(o.file, reg);
  configure_check(plan, reg);
  // The channels are resolved before anything runs: a typo costs no scenario run.
  const ChannelRef pose = o.pose_channel.empty() ? default_pose_channel(plan)
                                                 : find_channel(plan, o.pose_channel, SampleKind::kPose, "--pose");
  const ChannelRef imu = o.imu_channel.empty() ? default_imu_channel(plan)
                                               : find_channel(plan, o.imu_channel, SampleKind::kImu, "--imu");
  if (!pose.valid() || !imu.valid()) {
    std::cerr << "slvnav: " << o.file << ": no " << (pose.valid() ? "IMU" : "pose") << " channel to use; name one with "
              << (pose.valid() ? "--imu" : "--pose") << "\n";
    return kExitConfig;
  }
  const ScenarioData data = run_scenario(plan, reg);
  for (std::size_t i = 0; i < plan.nodes.size(); ++i) print_reports(plan.nodes[i].name, data.reports[i]);
  const std::vector<PoseSample>& poses = data.stream(pose).poses();
  const std::vector<ImuSample>& samples = data.stream(imu).imu();
  TimeOffsetOptions options;
  options.range_s = o.range_s;
  options.interval_s = o.interval_s;
  options.fit_rotation = !o.fixed_frames;
  const TimeOffsetResult r =
      estimate_time_offset(poses, samples, options, plan.channel_name(pose), plan.channel_name(imu));
  std::cout << format_time_offset(plan, pose, imu, r, options);
  // An optimum at the edge of the range is no estimate: say so in the exit code too.
  return r.all.at_edge ? kExitRuntime : kExitOk;
}

/// Prints the warnings of the scenario's nodes and of the methods.
/// One line per method that warned, for under the tables: its first warning, cut to fit a line, and how many more
/// there are; summary.json (methods.<name>.warnings_first) has them in full.
std::string method_notes(const ComparisonResult& r) {
  std::string out;
  for (const auto& m : r.methods) {
    if (m.report.warnings.empty()) continue;
    std::string first = m.report.warnings.front();
    if (first.size() > 100) first = first.substr(0, 97) + "...";
    out += "  " + m.name + ": " + first;
    if (m.report.warnings_total > 1) out += " (+" + std::to_string(m.report.warnings_total - 1) + " more)";
    out += "\n";
  }
  return out.empty() ? out : "notes (each method's first warning; all of them in summary.json, warnings_first):\n" + out;
}

void print_run_reports(const RunPlan& plan, const ComparisonResult& r) {
  for (std::size_t i = 0; i < plan.nodes.size(); ++i) print_reports(plan.nodes[i].name, r.scenario.reports[i]);
  for (const auto& m : r.methods) print_reports(m.name, m.report);
}

/// `slvnav evaluate ESTIMATE REFERENCE`: the generated comparison of one pose_channel method (evaluate_command.hpp),
/// run and written like compare's, with evaluate.yaml beside summary.json.
int cmd_evaluate(const Options& o) {
  PluginRegistry reg = make_registry(o);
  std::string text;
  try {
    text = evaluate_config_text(o.evaluate);
  } catch (const RuntimeError& e) {
    // A flag or file the command line named: exit 2, like an invalid configuration. Returned, not exited: this
    // runs in the supervised worker, whose completion the supervisor waits for (supervisor.hpp).
    std::cerr << "slvnav: " << e.what() << "\n(see slvnav --help)\n";
    return kExitConfig;
  }
  const RunPlan plan = build_plan_from_text(text, "slvnav evaluate (generated evaluate.yaml)", reg);
  configure_check(plan, reg);
  const std::string out =
      o.out.empty() ? (fs::path("results") / ("evaluate_" + fs::path(o.evaluate.estimate_file).stem().string())).string()
                    : o.out;
  check_output_target(out);
  // Staged first: the method's thread writes its files into it as it runs (comparison.hpp).
  StagedFolder folder(out);
  const ComparisonResult r = run_comparison(plan, reg, {}, 1, {}, RowOutput{RowPolicy::kWrite, folder.path().string()});
  print_run_reports(plan, r);
  OutputExtras extras;
  extras.files.emplace_back("evaluate.yaml", text);
  if (o.figures) extras.before_commit = [](const std::string& dir) { draw_figures(dir); };
  write_outputs(folder, plan, reg, r, {}, extras, 1);
  if (!o.quiet) {
    std::cout << format_metrics_table(plan, r, {}) << "\n";
    if (o.figures) std::cout << "figures: " << fs::absolute(out).lexically_normal().string() << "/figures\n";
    std::cout << "outputs: " << fs::absolute(out).lexically_normal().string()
              << " (summary.json, table.txt, evaluate.yaml, estimate/...)\n";
  }
  return kExitOk;
}

int cmd_run(const Options& o) {
  PluginRegistry reg = make_registry(o);
  RunPlan plan = build_plan(o.file, reg);
  const std::uint64_t file_seed = plan.seed;
  if (o.run >= 0) plan = with_seed(plan, monte_carlo_seed(file_seed, o.run));  // exactly run K's plan
  const std::string out = o.out.empty() ? (fs::path("results") / fs::path(o.file).stem()).string() : o.out;
  if (o.command == "validate" && !o.dry_run) {
    // Everything the manifests allow, and no plugin code beyond loading the libraries whose types the file names
    // (their static initialisers and manifest functions): no instance is created, configured or run.
    check_output_writable(out);
    std::cout << o.file << ": ok (" << plan.nodes.size() << " scenario nodes, " << plan.methods.size()
              << " methods, checked against the manifests of " << reg.libraries().size()
              << " plugin libraries; output folder " << out
              << " writable; no plugin was configured or run: --dry-run does that)\n";
    return kExitOk;
  }
  configure_check(plan, reg);
  if (o.command == "validate") {
    // --dry-run, beyond the configuration: run the scenario once (file readers check their data, simulators their
    // geometry), start every method on it and check that the output folder could be written.
    // A dry run writes no files: every output path of the scenario's nodes (parameters flagged kOutputPath, such as
    // cross_light_renderer's write_folder and cross_light_detector's figure10_folder) is cleared for this run, and a
    // plugin takes an empty output path as none. configure_check() above has checked them as given.
    RunPlan dry = plan;
    for (ScenarioNode& node : dry.nodes)
      for (std::size_t k = 0; k < node.type->param_count(); ++k) {
        const ParamSpec& spec = node.type->params()[k];
        if ((spec.flags & kOutputPath) != 0 && node.params.has(spec.name)) node.params.set(spec.name, std::string());
      }
    const ScenarioData data = run_scenario(dry, reg);
    std::size_t samples = 0;
    for (std::size_t i = 0; i < plan.nodes.size(); ++i) {
      print_reports(plan.nodes[i].name, data.reports[i]);
      for (const auto& s : data.outputs[i]) samples += s.size();
    }
    // Every method through its start (initial pose and biases from their source, the rest segment, the plugins'
    // configure and initialize): what run refuses before its first step, validate refuses with the same message.
    for (const MethodSpec& m : plan.methods) check_method_start(plan, m, data, reg);
    check_output_writable(out);
    std::cout << o.file << ": ok (" << plan.nodes.size() << " scenario nodes producing " << samples << " samples, "
              << plan.methods.size() << " methods; output folder " << out << " writable)\n";
    return kExitOk;
  }
  // A folder that would be refused is refused before anything runs.
  check_output_target(out);
  std::vector<int> chosen;
  if (o.command == "run" || !o.method.empty()) {
    if (o.method.empty()) {
      if (plan.methods.size() != 1) {
        std::string names;
        for (const auto& m : plan.methods) names += " " + m.name;
        std::cerr << "slvnav: " << o.file << " has " << plan.methods.size() << " methods; choose one with --method (" << names << " ), or use compare\n";
        return kExitConfig;
      }
      chosen.push_back(0);
    } else {
      for (std::size_t i = 0; i < plan.methods.size(); ++i)
        if (plan.methods[i].name == o.method) chosen.push_back(static_cast<int>(i));
      if (chosen.empty()) {
        std::vector<std::string> names;
        for (const auto& m : plan.methods) names.push_back(m.name);
        const std::string hint = closest_match(o.method, names);
        std::cerr << "slvnav: " << o.file << " has no method '" << o.method << "'" << (hint.empty() ? "" : "; did you mean '" + hint + "'?") << "\n";
        return kExitConfig;
      }
    }
  }
  for (const auto& m : plan.methods)
    if (m.fuses_reference)
      std::cerr << "WARNING: method '" << m.name << "' fuses the reference channel '" << plan.channel_name(plan.reference)
                << "' it is scored against: its errors are not an independent measure of accuracy\n";
  if (o.run >= 0 && !o.quiet)
    std::cout << "Monte Carlo run " << o.run << " of " << o.seeds << " alone: seed " << plan.seed << " (the file's seed "
              << file_seed << " is run 0)\n";
  const bool tty = !o.quiet && ::isatty(STDERR_FILENO);
  ProgressCallback progress;
  if (tty) {
    // The clock restarts with each phase: the time left is the current phase's (scenario, methods, runs).
    progress = [phase = std::string(), start = std::chrono::steady_clock::now()](const Progress& p) mutable {
      const auto now = std::chrono::steady_clock::now();
      if (phase != p.phase) {
        phase = p.phase;
        start = now;
      }
      const std::string line = format_progress(p, std::chrono::duration<double>(now - start).count());
      std::fprintf(stderr, "\r%-78s", line.c_str());
      std::fflush(stderr);
    };
  }
  // A Monte Carlo's run 0 is the plain comparison of the file: it runs once, as one of the runs, and its whole
  // result is the output folder's comparison.
  // The output folder is staged first: each method's thread writes its per-sample files into it as the method runs
  // (comparison.hpp), so that no row is held until the end; a failure removes it.
  StagedFolder folder(out);
  const RowOutput rows{RowPolicy::kWrite, folder.path().string()};
  ComparisonResult r;
  OutputExtras extras;
  std::string mc_table;
  if (o.shard) {
    // One shard of the Monte Carlo (shard.hpp): its runs' statistics into shard.json; shard 0 holds run 0 and
    // writes its outputs as compare --seeds N does, the others only shard.json.
    const bool has_first = o.shard->index == 0;
    const MonteCarloResult mc =
        run_monte_carlo(plan, reg, chosen, o.seeds, o.threads, progress, has_first ? &r : nullptr, rows, *o.shard);
    if (tty) std::fprintf(stderr, "\r%78s\r", "");
    extras.files.push_back({kShardFileName, shard_file(plan, o.file, chosen, o.seeds, *o.shard, mc)});
    if (has_first) {
      for (std::size_t i = 0; i < plan.nodes.size(); ++i) print_reports(plan.nodes[i].name, r.scenario.reports[i]);
      for (const auto& m : r.methods) print_reports(m.name, m.report);
      write_outputs(folder, plan, reg, r, chosen, extras, o.threads);
    } else {
      for (const auto& f : extras.files) write_file((folder.path() / f.first).string(), f.second);
      folder.commit();
    }
    if (!o.quiet) {
      std::cout << "shard " << o.shard->index << "/" << o.shard->count << " of " << o.seeds << " Monte Carlo runs: "
                << mc.runs.size() << " run(s) (";
      for (std::size_t k = 0; k < mc.run_numbers.size() && k < 4; ++k) std::cout << (k ? ", " : "") << mc.run_numbers[k];
      std::cout << (mc.run_numbers.size() > 4 ? ", ..." : "") << ") into " << fs::absolute(out).lexically_normal().string()
                << "/" << kShardFileName << "\nmerge every shard's folder with: slvnav merge DIR... --out DIR\n";
    }
    return kExitOk;
  }
  if (o.seeds > 0 && o.run < 0) {
    const MonteCarloResult mc = run_monte_carlo(plan, reg, chosen, o.seeds, o.threads, progress, &r, rows);
    extras = monte_carlo_files(plan, mc, chosen);
    mc_table = format_monte_carlo_table(plan, mc, chosen);
  } else {
    r = run_comparison(plan, reg, chosen, o.threads, progress, rows);
  }
  if (tty) std::fprintf(stderr, "\r%78s\r", "");
  // The data's warnings come first (they qualify everything after); a method's warnings are about its result and
  // are noted under the tables, one line each (all of them in summary.json), unless there are no tables (--quiet).
  for (std::size_t i = 0; i < plan.nodes.size(); ++i) print_reports(plan.nodes[i].name, r.scenario.reports[i]);
  if (o.quiet)
    for (const auto& m : r.methods) print_reports(m.name, m.report);
  if (o.figures) extras.before_commit = [](const std::string& dir) { draw_figures(dir); };
  write_outputs(folder, plan, reg, r, chosen, extras, o.threads);
  if (!o.quiet) {
    std::cout << format_table(plan, r, chosen, "rmse") << "\n" << format_table(plan, r, chosen, "max") << "\n";
    const std::string notes = method_notes(r);
    if (!notes.empty()) std::cout << notes << "\n";
    const std::string metrics = format_metrics_table(plan, r, chosen);
    if (!metrics.empty()) std::cout << metrics << "\n";
    if (!mc_table.empty())
      std::cout << mc_table << "each run's seed: montecarlo_runs.csv; re-run run K alone: slvnav compare " << o.file
                << " --seeds " << o.seeds << " --run K\n\n";
    if (o.figures) std::cout << "figures: " << fs::absolute(out).lexically_normal().string() << "/figures\n";
    std::cout << "outputs: " << fs::absolute(out).lexically_normal().string() << " (summary.json, table.txt, <method>/...)\n";
  }
  return kExitOk;
}

/// `slvnav merge SHARD_DIR...` (shard.hpp): the shards' folders into the folder compare --seeds N writes.
int cmd_merge(const Options& o) {
  const MergedShards shards = read_shards(o.merge_dirs);
  const std::string out =
      o.out.empty() ? (fs::path("results") / fs::path(shards.config_file).stem()).string() : o.out;
  std::function<void(const std::string&)> figures;
  if (o.figures) figures = [](const std::string& dir) { draw_figures(dir); };
  const std::string table = merge_shards(shards, out, figures);
  if (!o.quiet) {
    std::cout << table << "merged " << shards.shards << " shards of " << shards.runs << " runs of " << shards.config_file
              << "\n";
    if (o.figures) std::cout << "figures: " << fs::absolute(out).lexically_normal().string() << "/figures\n";
    std::cout << "outputs: " << fs::absolute(out).lexically_normal().string()
              << " (summary.json, table.txt, montecarlo.txt, <method>/...)\n";
  }
  return kExitOk;
}

/// What every Slurm job of this command line shares: this slvnav, the working directory, the threads per task
/// (one unless --threads says otherwise: the array's tasks are the parallelism), the plugin folders, the #SBATCH
/// options.
SlurmRequest slurm_request(const Options& o) {
  SlurmRequest req = o.slurm;
  boost::system::error_code ec;
  req.slvnav = fs::read_symlink("/proc/self/exe", ec).string();
  if (ec || req.slvnav.empty()) throw RuntimeError("cannot find the path of this slvnav (/proc/self/exe): " + ec.message());
  req.cwd = fs::current_path().string();
  req.threads = o.threads_given ? o.threads : 1;
  for (const auto& p : o.plugin_paths) req.plugin_paths.push_back(fs::absolute(p).lexically_normal().string());
  return req;
}

/// `slvnav slurm FILE --seeds N --shards M` (slurm.hpp): the configuration is checked here, before anything is
/// submitted, so that a mistake costs no queue time.
int cmd_slurm(const Options& o) {
  PluginRegistry reg = make_registry(o);
  const RunPlan plan = build_plan(o.file, reg);
  configure_check(plan, reg);  // every plugin configured once here, as tune does: a refusal costs no queue time
  const std::string out = o.out.empty() ? (fs::path("results") / fs::path(o.file).stem()).string() : o.out;
  check_output_target(out);
  SlurmRequest req = slurm_request(o);
  req.file = o.file;
  req.out = out;
  req.work = fs::absolute(out).lexically_normal().string() + "_slurm";
  req.seeds = o.seeds;
  req.figures = o.figures;
  const SlurmScripts scripts = write_slurm_jobs(req);
  if (o.print_only) {
    std::cout << "scripts: " << scripts.array_script << "\n         " << scripts.merge_script << "\nsubmit with:\n  "
              << scripts.array_submit << "   # prints the array job's id\n  " << scripts.merge_submit
              << "   # DEPENDENCY = that id\n";
    return kExitOk;
  }
  const auto [array_id, merge_id] = submit_slurm_jobs(scripts);
  std::cout << "submitted: array job " << array_id << " (" << req.shards << " shards of " << req.seeds
            << " runs), merge job " << merge_id << " (after it)\nresult: " << fs::absolute(out).lexically_normal().string()
            << "; logs: " << req.work
            << "/logs/; progress: squeue -j " << array_id << "," << merge_id << "\n";
  return kExitOk;
}

/// `slvnav tune FILE` (tune.hpp): the search, the landscape and the held-out check, into an output folder swapped
/// in whole like compare's.
int cmd_tune(const Options& o) {
  PluginRegistry reg = make_registry(o);
  const RunPlan plan = build_plan(o.file, reg);  // checks the tune: block with the rest
  Diagnostics diag;
  const ConfigNode root = load_config_file(o.file, diag);
  if (!diag.empty()) throw ConfigError(diag);
  const std::optional<TuneSpec> spec = read_tune(root, plan, reg, diag, true);
  if (!diag.empty()) throw ConfigError(diag);
  if (!spec) {
    std::cerr << "slvnav: " << o.file << " has no tune: block (README, \"Tuning\")\n";
    return kExitConfig;
  }
  configure_check(plan, reg);
  const std::string out =
      o.out.empty() ? (fs::path("results") / (fs::path(o.file).stem().string() + "_tune")).string() : o.out;
  check_output_writable(out);
  const bool tty = !o.quiet && ::isatty(STDERR_FILENO);
  const auto started = std::chrono::steady_clock::now();
  std::size_t shown = 0;
  TuneBatch batch;
  if (o.slurm_tune) {
    // Each evaluation's seeds as one job array (slurm.hpp), this process waiting for it: the evaluation's file
    // and its shards in <out>_slurm/evaluation_<n>/.
    SlurmRequest req = slurm_request(o);
    req.method = spec->tuned_name;
    const fs::path work = fs::absolute(out).lexically_normal().string() + "_slurm";
    batch = [req, work, n = 0](const std::string& yaml, int runs) mutable {
      const fs::path dir = work / ("evaluation_" + std::to_string(n++));
      fs::create_directories(dir);
      SlurmRequest r = req;
      r.file = (dir / "evaluation.yaml").string();
      write_file(r.file, yaml);
      r.seeds = runs;
      r.shards = std::min(runs, req.shards > 0 ? req.shards : runs);
      std::vector<std::string> shard_dirs;
      const std::string script = write_array_script(r, dir.string(), shard_dirs);
      run_array_and_wait(script, (dir / "logs").string());
      return read_shards(shard_dirs).mc;
    };
  }
  const TuneResult r = run_tune(root, plan, *spec, reg, o.threads, [&](std::size_t i) {
    shown = i + 1;
    if (tty) std::fprintf(stderr, "\r%-78s", ("tune: evaluation " + std::to_string(shown)).c_str());
  }, batch);
  if (tty) std::fprintf(stderr, "\r%78s\r", "");
  const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  StagedFolder folder(out);
  for (const auto& [name, content] : tune_files(plan, *spec, r, o.file, out))
    write_file((folder.path() / name).string(), content);
  folder.commit();
  if (!o.quiet) {
    std::cout << format_tune_table(*spec, r);
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.1f", seconds);
    std::cout << "time: " << buf << " s (" << r.evaluations.size() << " x " << r.tune_seeds.size()
              << " runs, then 2 x " << r.held_out_seeds.size() << " held-out runs)\n"
              << "outputs: " << fs::absolute(out).lexically_normal().string()
              << " (tuned.yaml, tune.json, landscape.csv, tune.txt)\n";
  }
  return kExitOk;
}

/// `slvnav figure10 FILE --frame K`: the detector's Figure 10 overlay of frame K (plugins/cross_light_image,
/// figure10.hpp), set up on the command line instead of in the YAML: the detector node gets figure10_frames: [K]
/// and figure10_folder: DIR; only it and the scenario nodes it depends on run (no method, no output folder), and
/// with a renderer in front (its `rate`, on the clock) the run is cropped just past frame K.
int cmd_figure10(const Options& o) {
  PluginRegistry reg = make_registry(o);
  RunPlan plan = build_plan(o.file, reg);
  int detector = -1;
  for (std::size_t i = 0; i < plan.nodes.size(); ++i) {
    if (plan.nodes[i].type->type_name != "cross_light_detector") continue;
    if (detector >= 0) {
      std::cerr << "slvnav: " << o.file << " has more than one cross_light_detector ('" << plan.nodes[detector].name
                << "', '" << plan.nodes[i].name << "'); figure10 draws one\n";
      return kExitConfig;
    }
    detector = static_cast<int>(i);
  }
  if (detector < 0) {
    std::cerr << "slvnav: " << o.file << " has no cross_light_detector node (figure10 draws its frames)\n";
    return kExitConfig;
  }
  const std::string out = o.out.empty()
                              ? (fs::path("results") / (fs::path(o.file).stem().string() + "_figure10")).string()
                              : o.out;
  const std::string folder = fs::absolute(out).lexically_normal().string();
  // The detector and its inputs, transitively (nodes are in dependency order), renumbered.
  std::vector<bool> needed(plan.nodes.size(), false);
  needed[static_cast<std::size_t>(detector)] = true;
  for (int i = detector; i >= 0; --i)
    if (needed[static_cast<std::size_t>(i)])
      for (const ChannelRef& in : plan.nodes[static_cast<std::size_t>(i)].inputs) needed[static_cast<std::size_t>(in.node)] = true;
  std::vector<int> index(plan.nodes.size(), -1);
  std::vector<ScenarioNode> nodes;
  for (std::size_t i = 0; i < plan.nodes.size(); ++i) {
    if (!needed[i]) continue;
    index[i] = static_cast<int>(nodes.size());
    nodes.push_back(plan.nodes[i]);
    for (ChannelRef& in : nodes.back().inputs) in.node = index[static_cast<std::size_t>(in.node)];
  }
  ScenarioNode& det = nodes[static_cast<std::size_t>(index[static_cast<std::size_t>(detector)])];
  det.params.set("figure10_frames", std::vector<double>{static_cast<double>(o.frame)});
  det.params.set("figure10_folder", folder);
  // A renderer on the clock makes frame K at about K / rate (+ jitter < half a period): stop one period after it.
  const ScenarioNode& camera = nodes[static_cast<std::size_t>(det.inputs.at(0).node)];
  if (camera.params.has("rate") && !(camera.params.has("frames") && camera.params.text("frames") == "samples")) {
    const double t = (static_cast<double>(o.frame) + 1.5) / camera.params.real("rate");
    if (plan.duration_s <= 0.0 || t < plan.duration_s) plan.duration_s = t;
  }
  plan.nodes = std::move(nodes);
  plan.methods.clear();
  plan.reference = ChannelRef{};
  configure_check(plan, reg);
  const ScenarioData data = run_scenario(plan, reg);
  for (std::size_t i = 0; i < plan.nodes.size(); ++i) print_reports(plan.nodes[i].name, data.reports[i]);
  const std::size_t d = static_cast<std::size_t>(index[static_cast<std::size_t>(detector)]);
  const auto written = data.reports[d].counters.find("figure10_written");
  if (written == data.reports[d].counters.end() || written->second < 1) {
    std::int64_t frames = 0;
    for (const auto& [name, n] : data.reports[d].counters)
      if (name.rfind("frames_", 0) == 0 && name != "frames_tracked") frames += n;
    std::cerr << "slvnav: error: " << o.file << ": detector '" << plan.nodes[d].name << "' received " << frames
              << " images (frames 0-" << frames - 1 << "); there is no frame " << o.frame << " to draw\n";
    return kExitRuntime;
  }
  const std::string png = (fs::path(folder) / ("figure10_frame" + std::to_string(o.frame) + ".png")).string();
  std::cout << "figure10: " << png << "\n";
  return kExitOk;
}

/// The command itself, in the supervised child (or in this process with --no-supervisor).
int run_command(const Options& o) {
  try {
    if (o.command == "plugins") return cmd_plugins(o);
    if (o.command == "time-offset") return cmd_time_offset(o);
    if (o.command == "config") return cmd_config(o);
    if (o.command == "evaluate") return cmd_evaluate(o);
    if (o.command == "tune") return cmd_tune(o);
    if (o.command == "merge") return cmd_merge(o);
    if (o.command == "slurm") return cmd_slurm(o);
    if (o.command == "figure10") return cmd_figure10(o);
    return cmd_run(o);
  } catch (const ConfigError& e) {
    std::cerr << e.diagnostics().str();
    std::cerr << "slvnav: " << o.file << ": " << e.diagnostics().size() << " problem(s); nothing was run\n";
    return kExitConfig;
  } catch (const PluginLoadError& e) {
    std::cerr << e.what();
    return kExitPluginLoad;
  } catch (const RuntimeError& e) {
    std::cerr << "slvnav: error: " << e.what() << "\n";
    return kExitRuntime;
  } catch (const std::exception& e) {
    std::cerr << "slvnav: error: " << e.what() << "\n";
    return kExitRuntime;
  }
}

}  // namespace

int main(int argc, char** argv) {
  // Line-buffered stdout, also into a pipe or a file (where it is block-buffered by default): a plugin's fault
  // ends the process without flushing, and what the command had printed (a table, a note) would be lost with it.
  // slvnav prints tables and notes, not bulk data, so a write per line costs nothing; and nothing is buffered at
  // the fork of the supervised worker, so nothing is printed twice.
  std::setvbuf(stdout, nullptr, _IOLBF, BUFSIZ);
  // A reader that stops early (`slvnav plugins | grep -q x`, `| head`) then closes the pipe while lines are still
  // being written: with SIGPIPE's default the command would die by it (exit 141, a failure under `set -o
  // pipefail`) half-way through its work. Ignored, the writes fail with EPIPE and the command finishes: stdout is a
  // report, the results are in the output folder. (An ignored signal stays ignored in the plot script.)
  std::signal(SIGPIPE, SIG_IGN);
  // Every block of 1 MiB or more (the scenario's streams, the pose pairs of the metrics) is its own mapping, handed
  // back to the system when freed: with glibc's default, whose threshold rises to the largest block freed, the old
  // buffers of a growing stream stay resident in the heap (100 instead of 135 MiB at 3000 s of flight).
  mallopt(M_MMAP_THRESHOLD, 1 << 20);
  // Up to 16 MiB freed at the top of a heap stays there for the next method's buffers, instead of going back to
  // the system above glibc's 128 KiB and being faulted in again page by page (about 500 faults of the five-method
  // job, 2-5 % of its CPU on this virtual machine; 399 284 -> 5 540 for images.yaml, whose frames were returned and
  // faulted in again one by one; README "Memory and time over flight length"). The memory kept is memory the run
  // held a moment before: the peaks rose by 1-2 MiB together with the pose pairs now held (the same table).
  mallopt(M_TRIM_THRESHOLD, 16 << 20);
  const Options o = parse_args(argc, argv);
  // Before any thread or plugin exists: from here on plugin code runs only in the child (supervisor.hpp).
  if (o.supervised) {
    try {
      if (const std::optional<int> code = supervise(o.plugin_timeout_s)) return *code;
    } catch (const std::exception& e) {
      std::cerr << "slvnav: warning: " << e.what() << "; running unsupervised (a plugin crash will not be named)\n";
    }
  }
  const int code = run_command(o);
  std::cout.flush();
  report_completion(code);
  return code;
}
