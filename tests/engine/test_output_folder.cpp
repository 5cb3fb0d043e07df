// The output folder (engine/src/output_folder.cpp): only slvnav's own folders are replaced, never the working
// directory, its ancestors or the home folder; the swap leaves the old or the new result under the final name at
// every step, also when the process is killed there; temporaries of dead runs are cleaned up by the next run.
#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/output_folder.hpp>

#include <boost/filesystem.hpp>
#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace slvnav::engine {
namespace {

namespace fs = boost::filesystem;

std::string read_text(const fs::path& p) {
  std::ifstream in(p.string(), std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

void write_text(const fs::path& p, const std::string& text) { std::ofstream(p.string(), std::ios::binary) << text; }

/// A fresh folder under the temporary directory, removed with the fixture.
class OutputFolder : public ::testing::Test {
 protected:
  void SetUp() override {
    root_ = fs::temp_directory_path() / fs::unique_path("slvnav-outdir-%%%%%%");
    fs::create_directories(root_);
    out_ = root_ / "out";
  }
  void TearDown() override {
    boost::system::error_code ec;
    fs::remove_all(root_, ec);
  }

  /// A complete run: the staged folder gets `value` and is committed.
  void write_output(const std::string& value) {
    StagedFolder f(out_.string());
    write_text(f.path() / "value", value);
    f.commit();
  }

  /// The names in root_ other than "out" (temporaries left behind).
  std::vector<std::string> leftovers() const {
    std::vector<std::string> names;
    for (fs::directory_iterator it(root_), end; it != end; ++it)
      if (it->path().filename() != "out") names.push_back(it->path().filename().string());
    return names;
  }

  /// The message of the RuntimeError that check_output_target(dir) throws, or "" when it accepts dir.
  static std::string refusal(const std::string& dir) {
    try {
      check_output_target(dir);
    } catch (const RuntimeError& e) {
      return e.what();
    }
    return "";
  }

  fs::path root_, out_;
};

/// A PID whose process has ended (and been reaped): what a killed run's temporaries carry.
long dead_pid() {
  const pid_t pid = ::fork();
  if (pid == 0) ::_exit(0);
  int status = 0;
  ::waitpid(pid, &status, 0);
  return static_cast<long>(pid);
}

TEST_F(OutputFolder, EveryFolderItWritesCarriesTheMarker) {
  write_output("one");
  EXPECT_EQ(read_text(out_ / "value"), "one");
  EXPECT_TRUE(fs::exists(out_ / kOutputMarker));
  write_output("two");  // its own folder: replaced
  EXPECT_EQ(read_text(out_ / "value"), "two");
  EXPECT_TRUE(fs::exists(out_ / kOutputMarker));
  EXPECT_TRUE(leftovers().empty());
}

TEST_F(OutputFolder, AFolderWithoutTheMarkerIsKept) {
  fs::create_directories(out_);
  write_text(out_ / "notes.txt", "my notes");
  const std::string why = refusal(out_.string());
  EXPECT_NE(why.find("exists and was not written by slvnav (it holds no .slvnav-output and is not empty)"),
            std::string::npos)
      << why;
  EXPECT_THROW(write_output("new"), RuntimeError);
  EXPECT_EQ(read_text(out_ / "notes.txt"), "my notes");
  EXPECT_FALSE(fs::exists(out_ / "value"));
  EXPECT_TRUE(leftovers().empty());
}

TEST_F(OutputFolder, AnEmptyFolderIsReplaced) {
  fs::create_directories(out_);
  EXPECT_EQ(refusal(out_.string()), "");
  write_output("new");
  EXPECT_EQ(read_text(out_ / "value"), "new");
}

TEST_F(OutputFolder, RefusesRootWorkingDirectoryItsAncestorsAndHome) {
  const fs::path cwd = fs::current_path();
  const fs::path work = root_ / "work" / "dir";
  fs::create_directories(work);
  fs::current_path(work);
  const char* home_env = std::getenv("HOME");
  const std::string saved_home = home_env ? home_env : "";
  const fs::path home = root_ / "home";
  fs::create_directories(home / "sub");
  ::setenv("HOME", home.string().c_str(), 1);

  EXPECT_NE(refusal("/").find("is the root folder"), std::string::npos) << refusal("/");
  EXPECT_NE(refusal(".").find("is the working directory"), std::string::npos) << refusal(".");
  EXPECT_NE(refusal(work.string() + "/").find("is the working directory"), std::string::npos);
  EXPECT_NE(refusal("..").find("contains the working directory"), std::string::npos) << refusal("..");
  EXPECT_NE(refusal("../..").find("contains the working directory"), std::string::npos);
  EXPECT_NE(refusal(home.string()).find("is the home folder"), std::string::npos) << refusal(home.string());
  fs::create_symlink(home, root_ / "link-to-home");
  EXPECT_NE(refusal((root_ / "link-to-home").string()).find("is the home folder"), std::string::npos);
  EXPECT_EQ(refusal((home / "sub").string()), "");  // inside the home folder is fine
  EXPECT_EQ(refusal("results/run"), "");
  // The refusal comes before anything is created or moved.
  EXPECT_THROW(StagedFolder(".."), RuntimeError);
  EXPECT_TRUE(fs::is_directory(work));
  EXPECT_TRUE(fs::is_directory(home / "sub"));

  if (home_env) ::setenv("HOME", saved_home.c_str(), 1);
  else ::unsetenv("HOME");
  fs::current_path(cwd);
}

TEST_F(OutputFolder, StaleTemporariesOfDeadRunsAreRemovedLiveOnesKept) {
  write_output("old");
  const long dead = dead_pid();
  const long live = static_cast<long>(::getppid());  // the test runner's parent: alive while this test runs
  for (const std::string kind : {".tmp-", ".old-"}) {
    fs::create_directories(root_ / (".out" + kind + std::to_string(dead)));
    write_text(root_ / (".out" + kind + std::to_string(dead)) / kOutputMarker, "");
  }
  fs::create_directories(root_ / (".out.tmp-" + std::to_string(live)));
  write_text(root_ / (".out.tmp-" + std::to_string(live)) / kOutputMarker, "");
  // A dead PID's folder that slvnav did not write (no marker, not empty) is not slvnav's to remove.
  const std::string foreign_name = ".out.tmp-" + std::to_string(dead_pid());
  const fs::path foreign = root_ / foreign_name;
  fs::create_directories(foreign);
  write_text(foreign / "mine.txt", "not slvnav's");
  // Another output's temporaries are not this one's.
  fs::create_directories(root_ / (".other.tmp-" + std::to_string(dead)));

  write_output("new");
  EXPECT_EQ(read_text(out_ / "value"), "new");
  std::vector<std::string> left = leftovers();
  std::sort(left.begin(), left.end());
  std::vector<std::string> expected = {".other.tmp-" + std::to_string(dead), foreign_name,
                                       ".out.tmp-" + std::to_string(live)};
  std::sort(expected.begin(), expected.end());
  EXPECT_EQ(left, expected);
}

/// Runs one output in a child process that is killed with SIGKILL at `kill_at` (a step of StagedFolder::commit,
/// or "writing": after the first file); returns whether it was killed there.
bool killed_run(const fs::path& out, const std::string& kill_at, bool exchange) {
  const pid_t pid = ::fork();
  if (pid == 0) {
    auto at = [&](const std::string& step) {
      if (step == kill_at) ::raise(SIGKILL);
    };
    try {
      StagedFolder f(out.string(), at, exchange);
      write_text(f.path() / "value", "new");
      at("writing");
      write_text(f.path() / "more", "more");
      f.commit();
    } catch (...) {
      ::_exit(2);
    }
    ::_exit(0);
  }
  int status = 0;
  ::waitpid(pid, &status, 0);
  return WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL;
}

struct KillCase {
  const char* step;
  bool exchange;
  const char* under_final;  ///< "old" or "new": what the final name holds right after the kill ("" = nothing)
  const char* after_next;   ///< what it holds once the next run has made its StagedFolder (before it commits)
};

// With the exchange, the final name holds the old or the new result at every step; without it (a filesystem that
// refuses RENAME_EXCHANGE) the one window between the two renames is closed by the next run, which moves the old
// result back before anything else.
TEST_F(OutputFolder, AKillAtAnyStepLeavesTheOldOrTheNewResult) {
  const KillCase cases[] = {
      {"writing", true, "old", "old"},     {"staged", true, "old", "old"},      {"exchanged", true, "new", "new"},
      {"writing", false, "old", "old"},    {"staged", false, "old", "old"},     {"moved_old", false, "", "old"},
      {"moved_new", false, "new", "new"},
  };
  for (const KillCase& c : cases) {
    SCOPED_TRACE(std::string(c.step) + (c.exchange ? " (exchange)" : " (two renames)"));
    fs::remove_all(root_);
    fs::create_directories(root_);
    write_output("old");
    ASSERT_TRUE(killed_run(out_, c.step, c.exchange)) << "the child was not killed at that step";
    EXPECT_EQ(fs::exists(out_ / "value") ? read_text(out_ / "value") : "", c.under_final);
    EXPECT_FALSE(leftovers().empty());  // the killed run's temporary (or the old result) is still there
    {
      StagedFolder next(out_.string());  // the next run: the dead run's temporaries go
      EXPECT_EQ(read_text(out_ / "value"), c.after_next);
      std::vector<std::string> left = leftovers();
      EXPECT_EQ(left, std::vector<std::string>{next.path().filename().string()});
      write_text(next.path() / "value", "next");
      next.commit();
    }
    EXPECT_EQ(read_text(out_ / "value"), "next");
    EXPECT_TRUE(leftovers().empty());
  }
}

TEST_F(OutputFolder, AnUncommittedFolderLeavesNothing) {
  write_output("old");
  {
    StagedFolder f(out_.string());
    write_text(f.path() / "value", "half");
  }  // an exception while writing: destroyed uncommitted
  EXPECT_EQ(read_text(out_ / "value"), "old");
  EXPECT_TRUE(leftovers().empty());
}

}  // namespace
}  // namespace slvnav::engine
