// The supervised child process of every command (supervisor.hpp): fork, a shared record of the plugin call in
// progress per thread, and the parent's verdict when the child ends without having reported completion.
#include <slvnav/engine/supervisor.hpp>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdint>
#include <cstring>
#include <fcntl.h>
#include <iostream>
#include <new>
#include <poll.h>
#include <stdexcept>
#include <string>
#include <sys/mman.h>
#include <sys/prctl.h>
#include <sys/wait.h>
#include <unistd.h>
#include <vector>

namespace slvnav::engine {

namespace {

constexpr int kMaxIdentities = 512;  // plugin types and libraries: the shipped set has about 40 types
constexpr int kMaxSlots = 300;       // threads calling plugins at once: --threads allows 256, plus the main thread

/// Who a plugin call belongs to; written once per type, when the registry accepts it (in the child).
struct Identity {
  char type[64];
  char library_name[64];
  char library_path[256];
};

/// The plugin call a thread is in. `seq` counts calls, so that the parent sees a call that does not return (the
/// same number, still active, for longer than the limit) apart from many short ones.
struct Slot {
  std::atomic<int> owner;  // 0: free; 1: held by a live thread of the child
  std::atomic<int> tid;    // the holder's thread id: the fault handler finds the crashing thread's slot by it
  std::atomic<int> active;
  std::atomic<std::uint64_t> seq;
  int identity;
  char node[128];
  char call[32];
};

/// The memory shared by the parent and the child, mapped before the fork.
struct Shared {
  std::atomic<int> completed;
  int exit_code;
  // Written by the child's fault handler: the slot of the thread that took the fault (kNoSlot: a thread that never
  // called a plugin), and the signal. faulted == 0: no fault seen (a kill from outside, or no handler ran).
  std::atomic<int> faulted;
  std::atomic<int> fault_slot;
  std::atomic<int> fault_signal;
  std::atomic<int> identities_used;
  Identity identities[kMaxIdentities];
  Slot slots[kMaxSlots];
};

// Lock-free atomics are address-free, which is what makes them work across the two processes.
static_assert(std::atomic<int>::is_always_lock_free && std::atomic<std::uint64_t>::is_always_lock_free);

Shared* g_shared = nullptr;  // set in the supervised child only: every scope is a no-op elsewhere
constexpr int kNoSlot = -1;

void copy_text(char* to, std::size_t size, const char* from, std::size_t length) {
  const std::size_t n = std::min(length, size - 1);
  std::memcpy(to, from, n);
  to[n] = '\0';
}

void copy_text(char* to, std::size_t size, const std::string& from) { copy_text(to, size, from.data(), from.size()); }

/// The slot of the calling thread, claimed on its first plugin call and freed when the thread ends (the
/// comparison starts new threads per run, so slots must come back). A thread that ends inside a plugin call ended
/// there by exit() (which runs this destructor, without unwinding the call) or pthread_exit(): its slot keeps the
/// call for the parent to read.
/// Without a sanitizer a thread has no alternate signal stack, and a stack overflow could not run the fault
/// handler: each thread that calls plugins gets one (ASan gives its threads their own; they are kept).
constexpr std::size_t kAltStackBytes = 64 * 1024;

struct ThreadSlot {
  int index = -1;
  bool tried = false;
  void* alt_stack = nullptr;
  ~ThreadSlot() {
    if (alt_stack != nullptr) {
      stack_t off{};
      off.ss_flags = SS_DISABLE;
      ::sigaltstack(&off, nullptr);
      ::munmap(alt_stack, kAltStackBytes);
    }
    if (index >= 0 && g_shared != nullptr && g_shared->slots[index].active.load(std::memory_order_acquire) == 0)
      g_shared->slots[index].owner.store(0, std::memory_order_release);
  }
};

int thread_slot() {
  thread_local ThreadSlot t;
  if (t.index >= 0 || t.tried) return t.index;
  t.tried = true;
  for (int i = 0; i < kMaxSlots; ++i) {
    int expected = 0;
    if (g_shared->slots[i].owner.compare_exchange_strong(expected, 1, std::memory_order_acq_rel)) {
      g_shared->slots[i].tid.store(static_cast<int>(::gettid()), std::memory_order_release);
      t.index = i;
      break;
    }
  }
  stack_t current{};
  if (::sigaltstack(nullptr, &current) == 0 && (current.ss_flags & SS_DISABLE) != 0) {
    void* mem = ::mmap(nullptr, kAltStackBytes, PROT_READ | PROT_WRITE, MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
    if (mem != MAP_FAILED) {
      stack_t alt{};
      alt.ss_sp = mem;
      alt.ss_size = kAltStackBytes;
      if (::sigaltstack(&alt, nullptr) == 0) t.alt_stack = mem;
      else ::munmap(mem, kAltStackBytes);
    }
  }
  return t.index;  // -1 with every slot taken: this thread's calls go unnamed, never unsupervised
}

// The fault handler of the child: it records which thread took the fault, so that with methods on several
// threads the verdict names that thread's call, and then hands the signal on to whoever had it before (ASan's
// handler, which reports and aborts, or the default action), so sanitizer reports are kept.
constexpr int kFaultSignals[] = {SIGSEGV, SIGBUS, SIGFPE, SIGILL, SIGABRT};
struct sigaction g_previous[NSIG];

void on_fault(int sig, siginfo_t* info, void* context) {
  if (g_shared != nullptr && g_shared->faulted.load(std::memory_order_acquire) == 0) {
    const int tid = static_cast<int>(::gettid());
    int slot = kNoSlot;
    for (int i = 0; i < kMaxSlots && slot == kNoSlot; ++i)
      if (g_shared->slots[i].owner.load(std::memory_order_acquire) != 0 &&
          g_shared->slots[i].tid.load(std::memory_order_acquire) == tid)
        slot = i;
    g_shared->fault_slot.store(slot, std::memory_order_release);
    g_shared->fault_signal.store(sig, std::memory_order_release);
    g_shared->faulted.store(1, std::memory_order_release);
  }
  const struct sigaction& prev = g_previous[sig];
  if ((prev.sa_flags & SA_SIGINFO) != 0 && prev.sa_sigaction != nullptr) {
    prev.sa_sigaction(sig, info, context);
    return;
  }
  if ((prev.sa_flags & SA_SIGINFO) == 0 && prev.sa_handler != SIG_DFL && prev.sa_handler != SIG_IGN) {
    prev.sa_handler(sig);
    return;
  }
  // The default action: pending until this handler returns (the signal is blocked in it), then the process ends
  // by it, with the usual status.
  ::signal(sig, SIG_DFL);
  ::raise(sig);
}

void install_fault_handler() {
  for (int sig : kFaultSignals) {
    struct sigaction sa {};
    sa.sa_sigaction = on_fault;
    sa.sa_flags = SA_SIGINFO | SA_ONSTACK;
    sigemptyset(&sa.sa_mask);
    ::sigaction(sig, &sa, &g_previous[sig]);
  }
}

std::string signal_name(int sig) {
  const char* abbrev = sigabbrev_np(sig);
  const char* text = strsignal(sig);
  return (abbrev ? "SIG" + std::string(abbrev) : "signal " + std::to_string(sig)) +
         (text ? " (" + std::string(text) + ")" : "");
}

/// "plugin NAME (type T, node 'N')" or, for a library being loaded, "plugin library PATH"; with the call.
struct CallText {
  std::string who;
  std::string where;  ///< "in configure", "while loading (...)"
  std::string library;
};

CallText describe(const Shared& s, const Slot& slot) {
  CallText c;
  const std::string call = slot.call;
  const int id = slot.identity;
  const Identity* ident = id >= 0 && id < std::min(s.identities_used.load(), kMaxIdentities) ? &s.identities[id] : nullptr;
  if (ident != nullptr && ident->type[0] == '\0') {
    c.who = std::string("plugin library ") + ident->library_path;
  } else {
    c.who = ident ? std::string("plugin ") + ident->library_name + " (type " + ident->type + ", node '" + slot.node + "')"
                  : std::string("a plugin (node '") + slot.node + "')";
    if (ident) c.library = ident->library_path;
  }
  c.where = call == "load"     ? "while loading (its static initialisers or its manifest functions)"
            : call == "unload" ? "while unloading (its static destructors)"
                               : "in " + call;
  return c;
}

/// The active calls of the child, each described.
std::vector<CallText> active_calls(const Shared& s) {
  std::vector<CallText> out;
  for (const Slot& slot : s.slots)
    if (slot.owner.load(std::memory_order_acquire) != 0 && slot.active.load(std::memory_order_acquire) != 0)
      out.push_back(describe(s, slot));
  return out;
}

/// One line per active call: "<who> <what> <where><after> (library <path>)".
std::string verdict(const std::vector<CallText>& calls, const std::string& what, const std::string& after = "") {
  std::string out;
  for (std::size_t i = 0; i < calls.size(); ++i) {
    const CallText& c = calls[i];
    out += (i == 0 ? "slvnav: " : "slvnav: or ") + c.who + " " + what + " " + c.where + after +
           (c.library.empty() ? "" : " (library " + c.library + ")") + "\n";
  }
  if (calls.size() > 1)
    out = "slvnav: " + std::to_string(calls.size()) + " plugin calls were in progress on several threads:\n" + out;
  return out;
}

bool is_termination_request(int sig) {
  return sig == SIGINT || sig == SIGTERM || sig == SIGHUP || sig == SIGKILL || sig == SIGQUIT || sig == SIGPIPE;
}

/// Waits for the child, killing it when one call has been in progress longer than `timeout_s`. Returns the wait
/// status; `hung` receives the calls in progress when it was killed for that.
int wait_for_child(pid_t pid, int ready_fd, Shared& s, double timeout_s, std::vector<CallText>& hung) {
  using Clock = std::chrono::steady_clock;
  std::vector<std::uint64_t> seen(kMaxSlots, 0);
  std::vector<Clock::time_point> since(kMaxSlots, Clock::now());
  useconds_t pause_us = 50;  // without the pipe: the status is polled after 50 us, doubling to 20 ms
  for (;;) {
    // The pipe's write end dies with the child: poll() returns at once then, otherwise every 100 ms to look at the
    // calls in progress.
    if (ready_fd >= 0) {
      pollfd p{ready_fd, POLLIN, 0};
      if (::poll(&p, 1, 100) > 0 && (p.revents & (POLLHUP | POLLERR | POLLIN))) {
        char c;
        if (::read(ready_fd, &c, 1) <= 0) {
          ::close(ready_fd);
          ready_fd = -1;
        }
      }
    } else {
      // The pipe is gone: the child is exiting (its descriptors close moments before it can be waited for; a fixed
      // 20 ms here added up to 20 ms to every supervised run) or it closed the pipe itself (a plugin closing every
      // descriptor) and runs on: its status is polled, soon at first, then every 20 ms.
      ::usleep(pause_us);
      pause_us = std::min<useconds_t>(2 * pause_us, 20000);
    }
    int status = 0;
    const pid_t r = ::waitpid(pid, &status, WNOHANG);
    if (r == pid) {
      if (ready_fd >= 0) ::close(ready_fd);
      return status;
    }
    if (r < 0 && errno != EINTR) throw std::runtime_error(std::string("waiting for the worker: ") + std::strerror(errno));
    if (timeout_s <= 0) continue;
    const Clock::time_point now = Clock::now();
    for (int i = 0; i < kMaxSlots; ++i) {
      const Slot& slot = s.slots[i];
      const std::uint64_t seq = slot.seq.load(std::memory_order_acquire);
      if (seq != seen[static_cast<std::size_t>(i)] || slot.active.load(std::memory_order_acquire) == 0) {
        seen[static_cast<std::size_t>(i)] = seq;
        since[static_cast<std::size_t>(i)] = now;
        continue;
      }
      if (std::chrono::duration<double>(now - since[static_cast<std::size_t>(i)]).count() <= timeout_s) continue;
      hung.push_back(describe(s, slot));
    }
    if (hung.empty()) continue;
    ::kill(pid, SIGKILL);
    while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {
    }
    if (ready_fd >= 0) ::close(ready_fd);
    return status;
  }
}

std::string format_seconds(double s) {
  std::string t = std::to_string(s);
  while (!t.empty() && t.back() == '0') t.pop_back();
  if (!t.empty() && t.back() == '.') t.pop_back();
  return t;
}

}  // namespace

int register_plugin_identity(const std::string& type_name, const std::string& library_name,
                             const std::string& library_path) {
  if (g_shared == nullptr) return -1;
  const int id = g_shared->identities_used.fetch_add(1, std::memory_order_acq_rel);
  if (id >= kMaxIdentities) return -1;
  Identity& ident = g_shared->identities[id];
  copy_text(ident.type, sizeof ident.type, type_name);
  copy_text(ident.library_name, sizeof ident.library_name, library_name);
  copy_text(ident.library_path, sizeof ident.library_path, library_path);
  return id;
}

PluginCallScope::PluginCallScope(int identity, const std::string& node, const char* call) noexcept {
  if (g_shared == nullptr) return;
  const int index = thread_slot();
  if (index < 0) return;
  Slot& slot = g_shared->slots[index];
  slot.identity = identity;
  copy_text(slot.node, sizeof slot.node, node);
  copy_text(slot.call, sizeof slot.call, call, std::strlen(call));
  slot.seq.fetch_add(1, std::memory_order_release);
  slot.active.store(1, std::memory_order_release);
  slot_ = index;
}

PluginCallScope::~PluginCallScope() {
  if (slot_ >= 0) g_shared->slots[slot_].active.store(0, std::memory_order_release);
}

void report_completion(int code) {
  if (g_shared == nullptr) return;
  g_shared->exit_code = code;
  g_shared->completed.store(1, std::memory_order_release);
}

std::optional<int> supervise(double timeout_s) {
  void* mem = ::mmap(nullptr, sizeof(Shared), PROT_READ | PROT_WRITE, MAP_SHARED | MAP_ANONYMOUS, -1, 0);
  if (mem == MAP_FAILED) throw std::runtime_error(std::string("cannot map the supervisor's memory: ") + std::strerror(errno));
  Shared* s = new (mem) Shared();  // value-initialised: zero counters, free slots
  int fds[2];
  if (::pipe2(fds, O_CLOEXEC) != 0) {
    ::munmap(mem, sizeof(Shared));
    throw std::runtime_error(std::string("cannot create the supervisor's pipe: ") + std::strerror(errno));
  }
  const pid_t parent = ::getpid();
  const pid_t pid = ::fork();
  if (pid < 0) {
    const int err = errno;
    ::close(fds[0]);
    ::close(fds[1]);
    ::munmap(mem, sizeof(Shared));
    throw std::runtime_error(std::string("cannot fork the worker process: ") + std::strerror(err));
  }
  if (pid == 0) {
    ::close(fds[0]);  // the write end stays open (close-on-exec) until the child ends: the parent's wake-up
    // A parent killed while it waits must not leave the child running on: it would write the output unseen.
    ::prctl(PR_SET_PDEATHSIG, SIGKILL);
    if (::getppid() != parent) ::_exit(kExitPluginCrash);
    g_shared = s;
    install_fault_handler();
    return std::nullopt;
  }
  ::close(fds[1]);
  std::vector<CallText> hung;
  const int status = wait_for_child(pid, fds[0], *s, timeout_s, hung);
  const bool completed = s->completed.load(std::memory_order_acquire) != 0;
  const bool faulted = s->faulted.load(std::memory_order_acquire) != 0;
  std::vector<CallText> calls = active_calls(*s);
  if (faulted) {
    // The fault handler saw which thread took the fault: the suspects narrow to that thread's call, or to none
    // when it was in none (a fault in the engine, or on a thread a plugin started itself).
    const int slot = s->fault_slot.load(std::memory_order_acquire);
    calls.clear();
    if (slot != kNoSlot && s->slots[slot].active.load(std::memory_order_acquire) != 0)
      calls.push_back(describe(*s, s->slots[slot]));
  }
  // The signal of the fault itself: under ASan a SIGSEGV ends as ASan's abort (SIGABRT) or exit status.
  const int fault_signal = faulted ? s->fault_signal.load(std::memory_order_acquire) : 0;
  const int code = s->exit_code;
  ::munmap(mem, sizeof(Shared));
  const std::string kept = "slvnav: nothing was run to completion; an existing output folder keeps its previous result\n";
  if (!hung.empty()) {
    std::cerr << verdict(hung, "hung", ": no return within " + format_seconds(timeout_s) + " s (--plugin-timeout), so it was killed")
              << kept;
    return kExitPluginCrash;
  }
  if (WIFEXITED(status) && !faulted) {
    if (completed) return WEXITSTATUS(status);  // its own code, or a sanitizer's verdict at exit
    const std::string how = "ended the process with exit status " + std::to_string(WEXITSTATUS(status));
    if (calls.empty())
      std::cerr << "slvnav: the worker process " << how
                << " outside any plugin call, before its command completed (a plugin's thread or exit handler may "
                   "have ended it)\n";
    else
      std::cerr << verdict(calls, how, " (a plugin must return, not exit)");
    std::cerr << kept;
    return kExitPluginCrash;
  }
  const int sig = faulted ? fault_signal : WIFSIGNALED(status) ? WTERMSIG(status) : 0;
  if (calls.empty() && !faulted && (completed || is_termination_request(sig))) {
    if (!completed) {
      // Killed from outside (Ctrl-C, kill, the OOM killer): end the same way, as if there were no supervisor.
      std::signal(sig, SIG_DFL);
      ::raise(sig);
    }
    std::cerr << "slvnav: the worker process was killed by " << signal_name(sig)
              << " after its command completed (exit code " << code << "), while unloading\n";
    return kExitPluginCrash;
  }
  if (calls.empty())
    std::cerr << "slvnav: the worker process crashed with " << signal_name(sig)
              << (completed ? " after its command completed (exit code " + std::to_string(code) +
                                  "), outside any plugin call (a sanitizer's verdict at exit, or an engine fault)\n"
                            : std::string(" outside any plugin call (an engine fault, or a thread a plugin started)\n"));
  else
    std::cerr << verdict(calls, "crashed with " + signal_name(sig));
  if (!completed) std::cerr << kept;
  return kExitPluginCrash;
}

}  // namespace slvnav::engine
