// slvnav engine: the output folder, written beside its final place and swapped in whole, replacing only a folder
// that slvnav wrote itself.
#pragma once

#include <boost/filesystem/path.hpp>

#include <functional>
#include <string>

namespace slvnav::engine {

/// The file that marks a folder as slvnav's output: only a folder holding it (or an empty one) is ever replaced.
inline constexpr const char* kOutputMarker = ".slvnav-output";

/// Throws RuntimeError unless `dir` may be (re)written as an output folder: not the root folder, the working
/// directory or a folder that contains it, the home folder or a folder that contains it (symbolic links resolved),
/// and when it exists, a folder that is empty or holds kOutputMarker. `option` is what the user sets the folder
/// with, named in the refusal ("choose another --out"; the cross_light_renderer's "write_folder").
void check_output_target(const std::string& dir, const std::string& option = "--out");

/// The output folder written atomically. The files go into a hidden sibling `.NAME.tmp-PID` (the marker first),
/// which commit() swaps into place with one renameat2(RENAME_EXCHANGE), so that NAME holds the old result or the
/// new one at every instant; the old one, now under the temporary's name, is removed after. Where the filesystem
/// has no exchange (EINVAL, ENOSYS), NAME moves to `.NAME.old-PID` and the temporary to NAME: a kill between those
/// two renames leaves the old result under `.NAME.old-PID`, which the next run moves back. Temporaries of runs
/// whose process is gone are removed (or, that one case, moved back) when the next StagedFolder of NAME is made.
/// Destroyed uncommitted (an exception while writing), the temporary is removed and NAME is untouched.
class StagedFolder {
 public:
  /// `at_step` is called at each point between the steps of commit() with its name: "staged" (the temporary
  /// complete, nothing moved), "exchanged" (the new result under NAME, the old one not yet removed); without the
  /// exchange "moved_old" (NAME moved away) and "moved_new" (the temporary under NAME), so that a test can kill the
  /// process there. `exchange = false` takes the path of a filesystem without RENAME_EXCHANGE. `option` as for
  /// check_output_target(). Callers: the engine's output writer, and plugins that write a folder of their own
  /// (cross_light_renderer's write_folder), which link the static library slvnav_output_folder.
  explicit StagedFolder(const std::string& dir, std::function<void(const std::string&)> at_step = {},
                        bool exchange = true, std::string option = "--out");
  StagedFolder(const StagedFolder&) = delete;
  StagedFolder& operator=(const StagedFolder&) = delete;
  ~StagedFolder();

  /// The temporary folder to write into.
  const boost::filesystem::path& path() const { return tmp_; }
  /// Swaps the temporary into place; throws RuntimeError (the old result kept under its name) when it cannot.
  void commit();

 private:
  void step(const std::string& name) const;
  void clean_stale() const;

  boost::filesystem::path final_, tmp_, old_;
  std::function<void(const std::string&)> at_step_;
  bool exchange_ = true;
  std::string option_;
  bool committed_ = false;
};

}  // namespace slvnav::engine
