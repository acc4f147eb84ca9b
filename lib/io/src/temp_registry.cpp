#include "temp_registry.h"

#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <sys/syscall.h>
#include <unistd.h>

#include <atomic>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <mutex>

namespace voxmesh::io::detail {

namespace {

enum SlotState : int { kFree = 0, kFilling = 1, kFile = 2, kDirectory = 3 };

struct Slot {
  std::atomic<int> state{kFree};
  char path[PATH_MAX];
};

Slot slots[kMaxTempsInFlight];

constexpr int kSignals[] = {SIGINT, SIGTERM, SIGHUP};

// The commit protocol (begin_commit): each side announces itself, then looks at the
// other (sequentially consistent), so at least one of them sees the other.
std::atomic<bool> handler_running{false};
std::atomic<int> commits_in_progress{0};
thread_local sigset_t mask_before_commit;

sigset_t fatal_signal_set() {
  sigset_t set;
  sigemptyset(&set);
  for (int sig : kSignals) sigaddset(&set, sig);
  return set;
}

// getdents64 record layout (linux_dirent64, see getdents(2)); no libc wrapper is
// guaranteed async-signal-safe, the raw system call is.
struct LinuxDirent64 {
  unsigned long long d_ino;
  long long d_off;
  unsigned short d_reclen;
  unsigned char d_type;
  char d_name[1];
};

void remove_directory_entries(const char* dir) {
  const int fd = ::open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) return;
  alignas(8) static char buffer[8192];  // one handler at a time: SA_RESETHAND
  for (;;) {
    const long n = ::syscall(SYS_getdents64, fd, buffer, sizeof buffer);
    if (n <= 0) break;
    for (long at = 0; at < n;) {
      const auto* entry = reinterpret_cast<const LinuxDirent64*>(buffer + at);
      const char* name = entry->d_name;
      const bool dot = name[0] == '.' && (name[1] == 0 || (name[1] == '.' && name[2] == 0));
      if (!dot) ::unlinkat(fd, name, 0);
      at += entry->d_reclen;
    }
  }
  ::close(fd);
}

void on_fatal_signal(int sig) {
  const int saved_errno = errno;
  handler_running.store(true);
  // A commit on another thread finishes first: its output is complete, and its slots
  // are free by then.
  while (commits_in_progress.load() > 0) {
  }
  for (Slot& slot : slots) {
    const int state = slot.state.load(std::memory_order_acquire);
    if (state == kFile) {
      ::unlink(slot.path);
    } else if (state == kDirectory) {
      remove_directory_entries(slot.path);
      ::rmdir(slot.path);
    }
  }
  errno = saved_errno;
  // SA_RESETHAND restored the default action and SA_NODEFER leaves the signal unblocked:
  // this kills the process with `sig`, as if no handler had been installed.
  ::raise(sig);
}

void install_handlers() {
  for (int sig : kSignals) {
    struct sigaction current;
    if (::sigaction(sig, nullptr, &current) != 0) continue;
    if ((current.sa_flags & SA_SIGINFO) || current.sa_handler != SIG_DFL) continue;
    struct sigaction action;
    std::memset(&action, 0, sizeof action);
    action.sa_handler = on_fatal_signal;
    sigemptyset(&action.sa_mask);
    action.sa_flags = SA_RESETHAND | SA_NODEFER;
    ::sigaction(sig, &action, nullptr);
  }
}

}  // namespace

int register_temp(const std::string& path, bool directory) {
  static std::once_flag installed;
  std::call_once(installed, install_handlers);
  if (path.size() >= PATH_MAX) return -1;
  for (int i = 0; i < kMaxTempsInFlight; ++i) {
    int expected = kFree;
    if (!slots[i].state.compare_exchange_strong(expected, kFilling, std::memory_order_acq_rel)) {
      continue;
    }
    std::memcpy(slots[i].path, path.c_str(), path.size() + 1);
    slots[i].state.store(directory ? kDirectory : kFile, std::memory_order_release);
    return i;
  }
  return -1;
}

void unregister_temp(int slot) {
  if (slot < 0 || slot >= kMaxTempsInFlight) return;
  slots[slot].state.store(kFree, std::memory_order_release);
}

void begin_commit() {
  const sigset_t set = fatal_signal_set();
  pthread_sigmask(SIG_BLOCK, &set, &mask_before_commit);
  commits_in_progress.fetch_add(1);
  if (handler_running.load()) {
    // Another thread is removing the temporaries and will kill the process.
    commits_in_progress.fetch_sub(1);
    for (;;) ::pause();
  }
}

void end_commit() {
  commits_in_progress.fetch_sub(1);
  pthread_sigmask(SIG_SETMASK, &mask_before_commit, nullptr);
}

}  // namespace voxmesh::io::detail
