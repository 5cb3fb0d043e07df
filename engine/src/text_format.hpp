// Number formatting for the output files and tables (output.cpp, monte_carlo.cpp, trajectory_metrics.cpp):
// conversions into one growing string, checked per piece (TextBuffer's own calls) or once per row (TextBuffer::Row,
// output.cpp's per-sample rows).
//
// The text is byte for byte what printf writes for the same conversion ("%.*f", "%.9g", "%lld", "%0*lld"), in the C
// locale whatever the process's locale. The floating-point conversions (text_format.cpp) round the exact binary
// value in integer arithmetic where the result fits 64 bits and fall back to std::to_chars with a precision
// (specified "as if by printf") elsewhere: about a sixth of that to_chars' instructions, which was in turn several
// times faster than snprintf (whose per-call cost, and glibc's slower positional path once a library such as
// libquadmath registers printf hooks, dominated writing the per-sample CSV rows).
#pragma once

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>

namespace slvnav::engine {

/// printf "%.*f" of v into [out, end) (end - out >= 400 holds any double at decimals <= 19); returns the end of the
/// text. Throws std::length_error when the buffer is too small.
char* format_fixed(char* out, char* end, double v, int decimals);
/// printf "%.9g" of v into [out, end) (end - out >= 400); returns the end of the text.
char* format_general9(char* out, char* end, double v);
/// printf "%0<width>lld" of v at out (room for max(width, 20) characters): zero-padded to `width` characters, the
/// sign (if any) counted in the width; returns the end of the text.
char* format_zero_padded(char* out, std::int64_t v, int width);

/// Appends formatted values to a string that becomes one output file (or one row of it).
///
/// The text is written through a pointer into a string kept at least 400 characters longer than the text (the
/// room any single conversion needs), so that a character or a number costs a bounds check and its own digits:
/// std::string's append per piece was a third of the cost of a row.
class TextBuffer {
 public:
  /// Room for `bytes` more characters (callers reserve a whole file's estimated size once).
  void reserve(std::size_t bytes) { room(bytes); }

  TextBuffer& put(char c) {
    room(1);
    text_[size_++] = c;
    return *this;
  }
  TextBuffer& put(std::string_view s) {
    room(s.size());
    s.copy(&text_[size_], s.size());
    size_ += s.size();
    return *this;
  }
  /// printf "%.*f" (decimals after the point).
  TextBuffer& fixed(double v, int decimals) {
    room(kNumberRoom);
    size_ = static_cast<std::size_t>(format_fixed(at(), end(), v, decimals) - text_.data());
    return *this;
  }
  /// printf "%.9g" (9 significant digits, the shortest of fixed and exponent notation).
  TextBuffer& general9(double v) {
    room(kNumberRoom);
    size_ = static_cast<std::size_t>(format_general9(at(), end(), v) - text_.data());
    return *this;
  }
  /// printf "%lld" (any integer type).
  template <typename Int>
  TextBuffer& integer(Int v) {
    room(kNumberRoom);
    size_ = static_cast<std::size_t>(std::to_chars(at(), end(), v).ptr - text_.data());
    return *this;
  }
  /// printf "%0<width>lld": zero-padded to `width` characters, the sign (if any) counted in the width.
  TextBuffer& zero_padded(std::int64_t v, int width) {
    room(static_cast<std::size_t>(std::max(width, 0)) + kNumberRoom);
    size_ = static_cast<std::size_t>(format_zero_padded(at(), v, width) - text_.data());
    return *this;
  }

  class Row;
  /// A row of at most `numbers` numbers (each of fixed, general9, integer, zero_padded with width <= 20) and
  /// `chars` other characters (those of put), with room made once for all of them.
  Row row(std::size_t numbers, std::size_t chars);

  void clear() { size_ = 0; }
  std::size_t size() const { return size_; }
  std::string_view str() const { return std::string_view(text_.data(), size_); }
  std::string take() {
    text_.resize(size_);
    size_ = 0;
    return std::move(text_);
  }

 private:
  static constexpr std::size_t kNumberRoom = 400;  // 1e308 in fixed notation with 9 decimals is 318 characters
  char* at() { return &text_[size_]; }
  char* end() { return text_.data() + text_.size(); }
  void room(std::size_t n) {
    if (text_.size() - size_ < n + kNumberRoom) text_.resize(std::max(2 * text_.size(), size_ + n + 2 * kNumberRoom));
  }

  std::string text_;      ///< size_ characters of text, then room
  std::size_t size_ = 0;
};

/// One row of a TextBuffer written through a pointer, with one bounds check for the whole row (TextBuffer::row)
/// instead of one per character and number, which cost as much as a number's digits on the per-sample files'
/// rows (output.cpp, where each row function declares its row's size from its columns). The same conversions as
/// TextBuffer's calls of the same names. The text becomes part of the buffer when the Row is destroyed. A row longer
/// than declared is a bug of its caller: an overrun of up to kNumberRoom characters lands in the buffer's spare room
/// (TextBuffer::room keeps that much beyond any request) and is caught there, the process aborting with a message.
class TextBuffer::Row {
 public:
  Row(const Row&) = delete;
  Row& operator=(const Row&) = delete;
  ~Row() {
    if (p_ > limit_) {
      std::fputs("slvnav: internal error: a TextBuffer::Row was longer than its declared size\n", stderr);
      std::abort();
    }
    buffer_.size_ = static_cast<std::size_t>(p_ - buffer_.text_.data());
  }

  Row& put(char c) {
    *p_++ = c;
    return *this;
  }
  Row& put(std::string_view s) {
    s.copy(p_, s.size());
    p_ += s.size();
    return *this;
  }
  Row& fixed(double v, int decimals) {
    p_ = format_fixed(p_, p_ + kNumberRoom, v, decimals);
    return *this;
  }
  Row& general9(double v) {
    p_ = format_general9(p_, p_ + kNumberRoom, v);
    return *this;
  }
  template <typename Int>
  Row& integer(Int v) {
    p_ = std::to_chars(p_, p_ + kNumberRoom, v).ptr;
    return *this;
  }
  Row& zero_padded(std::int64_t v, int width) {
    p_ = format_zero_padded(p_, v, width);
    return *this;
  }

 private:
  friend class TextBuffer;
  Row(TextBuffer& buffer, std::size_t size)
      : buffer_(buffer), p_(buffer.at()), limit_(p_ + size) {}

  TextBuffer& buffer_;
  char* p_;
  char* const limit_;  ///< the end of the declared size
};

inline TextBuffer::Row TextBuffer::row(std::size_t numbers, std::size_t chars) {
  const std::size_t size = numbers * kNumberRoom + chars;
  room(size);
  return Row(*this, size);
}

/// The six error channels' column heads of the console tables (RMSE, Monte Carlo), each right-aligned in `width`.
inline std::string channel_column_heads(std::size_t width) {
  std::string out;
  for (const char* c : {"Roll/deg", "Pitch/deg", "Head/deg", "East/m", "North/m", "Height/m"}) {
    const std::string head(c);
    if (head.size() < width) out.append(width - head.size(), ' ');
    out += head;
  }
  return out;
}

/// One number of a console table (format_table, format_trajectory_metrics), right-aligned in `width`: printf's
/// "%.4f", or "%.3e" from 1e4 on (a diverged method stays readable); "n/a" when there is no value.
inline std::string table_cell(bool has_value, double v, int width) {
  char buf[48];
  if (!has_value) std::snprintf(buf, sizeof buf, "%*s", width, "n/a");
  else std::snprintf(buf, sizeof buf, std::abs(v) >= 1e4 ? "%*.3e" : "%*.4f", width, v);
  return buf;
}

}  // namespace slvnav::engine
