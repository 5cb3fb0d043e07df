#include <slvnav/engine/errors.hpp>
#include <slvnav/engine/streamed_file.hpp>

#include <utility>

namespace slvnav::engine {

StreamedFile::StreamedFile(std::string path, std::size_t flush_bytes)
    : path_(std::move(path)), out_(path_, std::ios::binary | std::ios::trunc), flush_bytes_(flush_bytes) {
  if (!out_) throw RuntimeError("cannot write '" + path_ + "'");
  pending_.reserve(flush_bytes_ + 1024);  // a row or two beyond the threshold before it flushes
}

void StreamedFile::write(std::string_view text) {
  pending_.append(text);
  if (pending_.size() >= flush_bytes_) flush();
}

void StreamedFile::flush() {
  out_.write(pending_.data(), static_cast<std::streamsize>(pending_.size()));
  pending_.clear();
  if (!out_) throw RuntimeError("cannot write '" + path_ + "' (disk full?)");
}

void StreamedFile::close() {
  flush();
  out_.close();
  if (!out_) throw RuntimeError("cannot write '" + path_ + "' (disk full?)");
}

void write_file(const std::string& path, std::string_view content) {
  StreamedFile f(path);
  f.write(content);
  f.close();
}

}  // namespace slvnav::engine
