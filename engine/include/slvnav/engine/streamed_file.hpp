// slvnav engine: an output file written in pieces as its text is produced, so that a file of any length costs one
// buffer instead of its whole text. Callers: output.cpp (every file of the output folder with per-sample rows:
// <method>/trajectory.csv, .tum, errors.csv, updates.csv, reference.csv, .tum), on the thread that produces the
// rows (the method's worker, comparison.cpp; or write_outputs()). One writer per file; not shared between threads.
#pragma once

#include <cstddef>
#include <fstream>
#include <string>
#include <string_view>

namespace slvnav::engine {

class StreamedFile {
 public:
  /// The pending text goes to the file once it holds this many bytes (64 KiB: few system calls, a small buffer).
  static constexpr std::size_t kFlushBytes = std::size_t{1} << 16;

  /// Creates (or truncates) `path`; throws RuntimeError naming it when it cannot.
  explicit StreamedFile(std::string path, std::size_t flush_bytes = kFlushBytes);
  StreamedFile(const StreamedFile&) = delete;
  StreamedFile& operator=(const StreamedFile&) = delete;

  /// Appends `text`; the bytes of the file are those of all the pieces in order, however they were split.
  void write(std::string_view text);
  /// Writes what is pending and closes the file; throws RuntimeError naming it when any write failed (disk full?).
  /// A file destroyed without close() is left incomplete: it lies in a staged folder, which is then removed.
  void close();

 private:
  void flush();

  std::string path_;
  std::ofstream out_;
  std::string pending_;
  std::size_t flush_bytes_;
};

/// A whole file from one text, with StreamedFile's errors (RuntimeError naming the file). Callers: output.cpp
/// (summary.json, table.txt, the extras) and `slvnav tune` (its output files), into a staged folder.
void write_file(const std::string& path, std::string_view content);

}  // namespace slvnav::engine
