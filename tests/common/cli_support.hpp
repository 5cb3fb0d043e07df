// Running the built `slvnav` program from a test (the target defines SLVNAV_EXE): exit code and merged output.
#pragma once

#include <array>
#include <cstdio>
#include <string>
#include <sys/wait.h>

namespace slvnav::engine::testing {

struct Outcome {
  int code = -1;       ///< exit status; -1 when the program did not exit normally
  std::string output;  ///< stdout and stderr
};

/// Runs `env SLVNAV_EXE args` through the shell (env may be empty, e.g. "SLVNAV_PLUGIN_PATH=/x").
inline Outcome run_slvnav(const std::string& env, const std::string& args) {
  const std::string cmd = env + " " + std::string(SLVNAV_EXE) + " " + args + " 2>&1";
  Outcome o;
  FILE* p = popen(cmd.c_str(), "r");
  if (p == nullptr) return o;
  std::array<char, 4096> buf;
  std::size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) o.output.append(buf.data(), n);
  const int status = pclose(p);
  o.code = WIFEXITED(status) ? WEXITSTATUS(status) : -1;
  return o;
}

}  // namespace slvnav::engine::testing
