// `slvnav slurm FILE --seeds N --shards M`: a sharded Monte Carlo as a Slurm job array and its merge as a job that
// depends on it (issue 15; README "Sharding and Slurm").
//
// write_slurm_jobs() writes two batch scripts into the work folder: shard_array.sbatch (array tasks 0..M-1, task i
// runs `slvnav compare FILE --seeds N --shard i/M --out WORK/shards/shard_i`) and merge.sbatch (`slvnav merge
// WORK/shards/shard_0 ... --out OUT`); submit_slurm_jobs() submits the first with `sbatch --parsable` and the second
// with `--dependency=afterok:<array job>`. The executable, work folder and shard paths are absolute, and
// directory on a cluster whose nodes share the file system; the jobs change into the submitting directory first, so
// that FILE and OUT keep the names the user gave them (summary.json records FILE as named: the merged folder equals
// the one `compare` run in that directory writes). Called by main.cpp.
#pragma once

#include <string>
#include <vector>

namespace slvnav::engine {

struct SlurmRequest {
  std::string slvnav;        ///< absolute path of the slvnav executable the jobs run
  std::string cwd;           ///< the working directory the jobs run in (the submitting one)
  std::string file;          ///< the configuration, as the user named it (relative to cwd), as summary.json says
  std::string out;           ///< the merged output folder, as named (relative to cwd)
  std::string work;          ///< the work folder: scripts, shards/, logs/ (default: OUT + "_slurm")
  int seeds = 0, shards = 0;
  int threads = 1;           ///< --threads of each shard, and its --cpus-per-task
  std::string partition;     ///< #SBATCH --partition (empty: the cluster's default)
  std::string time_limit;    ///< #SBATCH --time (empty: the partition's default)
  std::vector<std::string> sbatch_options;  ///< further #SBATCH lines, e.g. "--account=nav" or "--mem=2G"
  std::vector<std::string> plugin_paths;    ///< passed on as --plugin-path
  bool figures = false;      ///< merge with --figures
  std::string method;        ///< compare --method (a tune's evaluation: the tuned method alone); empty = all
};

struct SlurmScripts {
  std::string array_script, merge_script;  ///< their paths
  std::string array_submit, merge_submit;  ///< the sbatch command lines (the merge's with DEPENDENCY for the job id)
};

/// Writes the work folder (created; an existing one is reused, its old shards/ removed) and the two scripts.
/// Throws RuntimeError naming the path when it cannot.
SlurmScripts write_slurm_jobs(const SlurmRequest& request);

/// Submits the two scripts with the `sbatch` on PATH; returns the job ids (array, merge). Throws RuntimeError
/// with sbatch's own message when a submission fails.
std::pair<std::string, std::string> submit_slurm_jobs(const SlurmScripts& scripts);

/// One array job in `dir` (made, its old shards/ removed): dir/shard_array.sbatch, its tasks' folders
/// dir/shards/shard_i and logs dir/logs/; returns the script's path and the shard folders. Used by
/// write_slurm_jobs() and by `slvnav tune --slurm` (one array per evaluation).
std::string write_array_script(const SlurmRequest& request, const std::string& dir, std::vector<std::string>& shard_dirs);

/// Submits `script` with `sbatch --parsable --wait` and returns when its job has ended; throws RuntimeError when
/// sbatch refuses it or a task failed (with the end of that task's log from `log_dir`).
void run_array_and_wait(const std::string& script, const std::string& log_dir);

/// `s` quoted for a POSIX shell (single quotes).
std::string shell_quote(const std::string& s);

}  // namespace slvnav::engine
