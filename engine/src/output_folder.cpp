#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/output_folder.hpp>

#include <boost/filesystem.hpp>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <fcntl.h>
#include <fstream>
#include <sys/types.h>
#include <unistd.h>

namespace slvnav::engine {

namespace fs = boost::filesystem;

namespace {

constexpr const char* kMarkerText =
    "This folder was written by slvnav. slvnav replaces an existing output folder only when this file is in it.\n";

/// The absolute, normalised form of an output path, without the "." that boost leaves for a trailing slash.
fs::path output_path(const std::string& dir) {
  fs::path p = fs::absolute(fs::path(dir)).lexically_normal();
  while (p.filename() == "." && p.has_parent_path()) p = p.parent_path();
  return p;
}

/// Symbolic links resolved, so that a link to the home folder is the home folder.
fs::path real_path(const fs::path& p) {
  boost::system::error_code ec;
  const fs::path r = fs::weakly_canonical(p, ec);
  return ec ? p : r;
}

/// Whether `inner` is `outer` or lies inside it (both real paths).
bool is_within(const fs::path& inner, const fs::path& outer) {
  auto i = inner.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i)
    if (i == inner.end() || *o != *i) return false;
  return true;
}

/// A folder slvnav may remove or replace: one holding its marker, or an empty one.
bool slvnav_owned(const fs::path& dir) {
  boost::system::error_code ec;
  if (!fs::is_directory(dir, ec)) return false;
  return fs::is_empty(dir, ec) || fs::exists(dir / kOutputMarker, ec);
}

/// Whether a process of this id still runs (a PID whose process is gone answers ESRCH; EPERM means it runs).
bool process_alive(long pid) { return !(::kill(static_cast<pid_t>(pid), 0) == -1 && errno == ESRCH); }

/// The PID of `.STEM.tmp-PID` or `.STEM.old-PID`, or -1 when `name` is neither.
long temporary_pid(const std::string& name, const std::string& stem, const char* kind) {
  const std::string prefix = "." + stem + kind;
  if (name.size() <= prefix.size() || name.compare(0, prefix.size(), prefix) != 0) return -1;
  const std::string digits = name.substr(prefix.size());
  if (digits.size() > 9 || digits.find_first_not_of("0123456789") != std::string::npos) return -1;
  const long pid = std::strtol(digits.c_str(), nullptr, 10);
  return pid > 0 ? pid : -1;
}

}  // namespace

void check_output_target(const std::string& dir, const std::string& option) {
  const fs::path p = output_path(dir);
  const fs::path real = real_path(p);
  const std::string shown = "output folder '" + dir + "'" + (real.string() == dir ? "" : " (" + real.string() + ")");
  auto refuse = [&](const std::string& why) {
    throw RuntimeError(shown + " " + why + "; slvnav replaces a whole output folder, so it never writes there "
                                           "(choose another " + option + ")");
  };
  if (real == real.root_path()) refuse("is the root folder");
  boost::system::error_code ec;
  const fs::path cwd = real_path(fs::current_path(ec));
  if (!ec && is_within(cwd, real))
    refuse(cwd == real ? "is the working directory" : "contains the working directory '" + cwd.string() + "'");
  if (const char* home = std::getenv("HOME"); home != nullptr && *home != '\0') {
    const fs::path h = real_path(fs::path(home));
    if (h != h.root_path() && is_within(h, real))
      refuse(h == real ? "is the home folder" : "contains the home folder '" + h.string() + "'");
  }
  if (!fs::exists(real, ec)) return;
  if (!fs::is_directory(real, ec)) throw RuntimeError(shown + " exists and is not a folder");
  if (!slvnav_owned(real))
    throw RuntimeError(shown + " exists and was not written by slvnav (it holds no " + std::string(kOutputMarker) +
                       " and is not empty): slvnav replaces only its own output folders or empty ones; choose "
                       "another " + option + ", or move the folder away yourself");
}

StagedFolder::StagedFolder(const std::string& dir, std::function<void(const std::string&)> at_step, bool exchange,
                           std::string option)
    : final_(output_path(dir)), at_step_(std::move(at_step)), exchange_(exchange), option_(std::move(option)) {
  check_output_target(dir, option_);
  const fs::path parent = final_.parent_path();
  boost::system::error_code ec;
  fs::create_directories(parent, ec);
  if (ec) throw RuntimeError("cannot create the output folder's parent '" + parent.string() + "': " + ec.message());
  const std::string stem = final_.filename().string();
  tmp_ = parent / ("." + stem + ".tmp-" + std::to_string(::getpid()));
  old_ = parent / ("." + stem + ".old-" + std::to_string(::getpid()));
  clean_stale();
  fs::remove_all(tmp_, ec);  // our PID's: left by a process gone since, whose PID this one now has
  fs::create_directory(tmp_, ec);
  if (ec) throw RuntimeError("cannot write the output folder '" + final_.string() + "': " + ec.message());
  // The marker first: a temporary of a run killed while writing is slvnav's too, and removable.
  std::ofstream marker((tmp_ / kOutputMarker).string(), std::ios::binary | std::ios::trunc);
  marker << kMarkerText;
  marker.close();
  if (!marker) {
    fs::remove_all(tmp_, ec);
    throw RuntimeError("cannot write '" + (tmp_ / kOutputMarker).string() + "' (disk full?)");
  }
}

StagedFolder::~StagedFolder() {
  boost::system::error_code ec;
  if (!committed_) fs::remove_all(tmp_, ec);
}

void StagedFolder::step(const std::string& name) const {
  if (at_step_) at_step_(name);
}

void StagedFolder::clean_stale() const {
  const fs::path parent = final_.parent_path();
  const std::string stem = final_.filename().string();
  boost::system::error_code ec;
  std::vector<fs::path> tmps, olds;
  for (fs::directory_iterator it(parent, ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    const long tmp_pid = temporary_pid(name, stem, ".tmp-"), old_pid = temporary_pid(name, stem, ".old-");
    const long pid = tmp_pid > 0 ? tmp_pid : old_pid;
    // A live PID's temporary may be another run's, writing now (or a process that took a dead run's PID: kept).
    if (pid < 0 || process_alive(pid) || !slvnav_owned(it->path())) continue;
    (tmp_pid > 0 ? tmps : olds).push_back(it->path());
  }
  // A `.old-` of a dead run with no NAME: the fallback swap was killed between its two renames; that is the
  // last complete result, so it goes back under its name.
  for (const fs::path& old : olds) {
    if (!fs::exists(final_, ec)) {
      fs::rename(old, final_, ec);
      if (!ec) continue;
    }
    fs::remove_all(old, ec);
  }
  for (const fs::path& tmp : tmps) fs::remove_all(tmp, ec);
}

void StagedFolder::commit() {
  step("staged");
  check_output_target(final_.string(), option_);  // again: the folder may have changed while the run wrote
  boost::system::error_code ec;
  if (!fs::exists(final_, ec)) {
    fs::rename(tmp_, final_, ec);
    if (ec) throw RuntimeError("cannot move the output into '" + final_.string() + "': " + ec.message());
    committed_ = true;
    return;
  }
  if (exchange_) {
    if (::renameat2(AT_FDCWD, tmp_.c_str(), AT_FDCWD, final_.c_str(), RENAME_EXCHANGE) == 0) {
      committed_ = true;
      step("exchanged");
      fs::remove_all(tmp_, ec);  // the old result, now under the temporary's name
      return;
    }
    if (errno != EINVAL && errno != ENOSYS)
      throw RuntimeError("cannot replace the output folder '" + final_.string() + "': " + std::strerror(errno));
  }
  // No exchange on this filesystem: two renames, with the old result under `.NAME.old-PID` in between.
  fs::remove_all(old_, ec);
  fs::rename(final_, old_, ec);
  if (ec) throw RuntimeError("cannot replace the output folder '" + final_.string() + "': " + ec.message());
  step("moved_old");
  fs::rename(tmp_, final_, ec);
  if (ec) {
    const std::string why = ec.message();
    fs::rename(old_, final_, ec);
    throw RuntimeError("cannot move the output into '" + final_.string() + "': " + why);
  }
  committed_ = true;
  step("moved_new");
  fs::remove_all(old_, ec);
}

}  // namespace slvnav::engine
