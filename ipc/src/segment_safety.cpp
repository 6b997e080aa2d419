// Liveness locks and the SIGBUS guard of shared segments (segment_safety.hpp).

#include "teleassist/ipc/segment_safety.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>

#include <array>
#include <atomic>
#include <mutex>

namespace teleassist::ipc {

namespace {

struct flock byte_lock(off_t byte) noexcept {
  struct flock fl {};
  fl.l_type = F_WRLCK;
  fl.l_whence = SEEK_SET;
  fl.l_start = byte;
  fl.l_len = 1;
  return fl;
}

struct GuardedRange {
  std::atomic<bool> used{false};
  std::atomic<std::uintptr_t> base{0};
  std::atomic<std::size_t> bytes{0};
  std::atomic<std::uint64_t> faults{0};
};
std::array<GuardedRange, kGuardedMappings> g_guarded;
struct sigaction g_previous_sigbus {};
std::once_flag g_sigbus_installed;

extern "C" void on_sigbus(int signal_number, siginfo_t* info, void* context) {
  const auto address = reinterpret_cast<std::uintptr_t>(info->si_addr);
  for (auto& r : g_guarded) {
    const std::uintptr_t base = r.base.load(std::memory_order_acquire);
    const std::size_t bytes = r.bytes.load(std::memory_order_relaxed);
    if (base != 0 && address >= base && address - base < bytes) {
      void* p = mmap(reinterpret_cast<void*>(base), bytes, PROT_READ | PROT_WRITE,
                     MAP_FIXED | MAP_PRIVATE | MAP_ANONYMOUS, -1, 0);
      if (p != MAP_FAILED) {
        r.faults.fetch_add(1, std::memory_order_relaxed);
        return;  // the faulting access is retried, now on a zero page
      }
      break;
    }
  }
  if ((g_previous_sigbus.sa_flags & SA_SIGINFO) != 0 && g_previous_sigbus.sa_sigaction != nullptr) {
    g_previous_sigbus.sa_sigaction(signal_number, info, context);
    return;
  }
  if (g_previous_sigbus.sa_handler != SIG_DFL && g_previous_sigbus.sa_handler != SIG_IGN) {
    g_previous_sigbus.sa_handler(signal_number);
    return;
  }
  ::signal(SIGBUS, SIG_DFL);  // the access faults again and the process dies of SIGBUS
}

void install_sigbus_guard() noexcept {
  std::call_once(g_sigbus_installed, [] {
    struct sigaction sa {};
    sa.sa_sigaction = on_sigbus;
    sa.sa_flags = SA_SIGINFO | SA_ONSTACK;
    sigemptyset(&sa.sa_mask);
    ::sigaction(SIGBUS, &sa, &g_previous_sigbus);
  });
}

}  // namespace

bool try_lock_byte(int fd, off_t byte) noexcept {
  struct flock fl = byte_lock(byte);
  return fcntl(fd, F_OFD_SETLK, &fl) == 0;
}

bool byte_locked_by_other(int fd, off_t byte) noexcept {
  struct flock fl = byte_lock(byte);
  if (fcntl(fd, F_OFD_GETLK, &fl) != 0) return false;
  return fl.l_type != F_UNLCK;
}

int guard_mapping(void* base, std::size_t bytes) noexcept {
  if (base == nullptr || bytes == 0) return -1;
  install_sigbus_guard();
  for (std::size_t i = 0; i < g_guarded.size(); ++i) {
    bool expected = false;
    if (g_guarded[i].used.compare_exchange_strong(expected, true, std::memory_order_acq_rel)) {
      g_guarded[i].faults.store(0, std::memory_order_relaxed);
      g_guarded[i].bytes.store(bytes, std::memory_order_relaxed);
      g_guarded[i].base.store(reinterpret_cast<std::uintptr_t>(base), std::memory_order_release);
      return static_cast<int>(i);
    }
  }
  return -1;
}

void unguard_mapping(int slot) noexcept {
  if (slot < 0) return;
  auto& r = g_guarded[static_cast<std::size_t>(slot)];
  r.base.store(0, std::memory_order_release);
  r.used.store(false, std::memory_order_release);
}

std::uint64_t mapping_faults(int slot) noexcept {
  if (slot < 0) return 0;
  return g_guarded[static_cast<std::size_t>(slot)].faults.load(std::memory_order_relaxed);
}

}  // namespace teleassist::ipc
