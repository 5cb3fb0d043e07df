// slvnav engine: plugin code runs in a supervised child process, so that a plugin that crashes, ends the process or
// hangs is reported with its name instead of taking the engine down without a word (issue 12 item 4).
//
// Who calls what:
//   * main() calls supervise() once, after the command line is read and before any thread or plugin exists. It
//     forks: the parent only waits; the child (supervise() returns std::nullopt there) runs the whole command and,
//     when the command has finished (with any exit code of its own), calls report_completion() before it returns
//     from main(). A child that ends without reporting completion ended inside code that was not the engine's
//     command logic: the parent names the plugin call it was in (a signal: "crashed with SIGSEGV"; an exit:
//     "ended the process with exit status 0"), and exits with kExitPluginCrash (errors.hpp).
//   * The engine marks every call into plugin code with a PluginCallScope (plugin_call(), the registry's load,
//     create and destroy, configure_check()): the child writes the plugin's identity, the node and the call into
//     memory shared with the parent (mmap MAP_SHARED before the fork) on entry and clears it on return, so the
//     parent can read them after the child died. One slot per thread: methods run on several.
//   * The parent also watches each slot's call counter: a call that has not returned within the time limit
//     (--plugin-timeout) gets the child killed (SIGKILL) and reported as a hang of that call.
//   * The child's fault handler (SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT) records the faulting thread's slot and
//     the signal, then passes the signal on to the handler installed before it (ASan's, or the default action):
//     with several threads in plugin calls, the verdict names the faulting one. Each thread gets an alternate
//     signal stack on its first plugin call unless it has one (ASan's threads do), so a stack overflow is seen.
// Without supervise() (unit tests, `--no-supervisor`) every scope is a no-op and plugin code runs in the process.
// POSIX and Linux only (prctl(PR_SET_PDEATHSIG): the child dies with the parent).
#pragma once

#include <slvnav/engine/errors.hpp>

#include <optional>
#include <string>

namespace slvnav::engine {

/// The default time limit of one plugin call, in seconds (--plugin-timeout): far above any legitimate call of the
/// shipped plugins (a whole generate() of the largest log takes seconds), so only a hang reaches it.
inline constexpr double kDefaultPluginTimeoutS = 600.0;

/// Forks the command into a supervised child. Returns std::nullopt in the child, which then runs the command and
/// calls report_completion(); in the parent, returns the exit code to end with once the child has ended: the
/// child's own exit code when it reported completion, otherwise kExitPluginCrash after a message on stderr naming
/// the plugin, node and call. `timeout_s` <= 0: no time limit. Throws std::runtime_error when it cannot fork.
std::optional<int> supervise(double timeout_s);

/// Called by the child once its command has finished with exit code `code` (not called after a crash, by
/// definition). A no-op when not supervised.
void report_completion(int code);

/// Records a plugin type in the shared table (called by the registry for each type it accepts, and for a library
/// before it loads it, with `type_name` empty). Returns the id that PluginCallScope takes, or -1 when not
/// supervised or the table is full (the scope then names the node and call only).
int register_plugin_identity(const std::string& type_name, const std::string& library_name,
                             const std::string& library_path);

/// Marks one call into plugin code for the supervisor: `identity` from register_plugin_identity(), `node` the
/// node's label as the engine's messages give it, `call` the plugin function ("configure", "generate", ...).
/// Scopes do not nest per thread (a plugin does not call back into the engine's scoped calls); an inner one ends
/// the outer's record.
class PluginCallScope {
 public:
  PluginCallScope(int identity, const std::string& node, const char* call) noexcept;
  ~PluginCallScope();
  PluginCallScope(const PluginCallScope&) = delete;
  PluginCallScope& operator=(const PluginCallScope&) = delete;

 private:
  int slot_ = -1;
};

}  // namespace slvnav::engine
