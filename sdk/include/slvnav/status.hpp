// slvnav SDK: how plugins report failure. A plugin returns Status::error("...") with a message that names the
// offending file, line, key or sample; the engine prefixes the node's name and decides the exit code.
#pragma once

#include <string>
#include <utility>

namespace slvnav {

class Status {
 public:
  Status() = default;
  static Status ok() { return Status(); }
  static Status error(std::string message) { return Status(std::move(message)); }

  bool is_ok() const { return !failed_; }
  explicit operator bool() const { return !failed_; }
  const std::string& message() const { return message_; }

 private:
  explicit Status(std::string message) : failed_(true), message_(std::move(message)) {}
  bool failed_ = false;
  std::string message_;
};

}  // namespace slvnav
