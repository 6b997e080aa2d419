#pragma once
// Shared-memory segments that a broken or hostile local peer can also open (the event stream,
// the shm: CAN buses): liveness that does not trust PIDs, and a guard against SIGBUS from a peer
// that truncates a segment. docs/ipc.md "Liveness" and "A broken or hostile peer".

#include <sys/types.h>

#include <cstddef>
#include <cstdint>

namespace teleassist::ipc {

// ---- Liveness by lock ------------------------------------------------------------------------
// A process holds an open-file-description lock (F_OFD_SETLK) on one byte of the segment file for
// as long as it has the segment open; the kernel drops the lock when the process dies. A lock
// that can be taken therefore means nobody is there, whatever PID a header names (a crashed
// process's PID reused by another, a PID of another PID namespace). OFD locks rather than classic
// POSIX locks: two descriptors of one process conflict too, and closing another descriptor of the
// file does not drop the lock. The byte may lie past the end of the file.

// Takes the exclusive lock on `byte` of `fd`; false when another open file description holds it.
[[nodiscard]] bool try_lock_byte(int fd, off_t byte) noexcept;
// True when another open file description holds the lock on `byte` (one system call: not for
// the steady state of an RT loop).
[[nodiscard]] bool byte_locked_by_other(int fd, off_t byte) noexcept;

// ---- SIGBUS guard ----------------------------------------------------------------------------
// A peer that can open a segment read-write can ftruncate it; the next access to a page past the
// new end raises SIGBUS, which would kill the process — for teleassist-rt without a safe stop.
// A registered mapping is guarded: the process-wide SIGBUS handler replaces the whole faulting
// mapping by private zero pages (an anonymous MAP_FIXED mapping, one system call) and counts the
// fault, so the access that faulted completes and the process carries on with a mapping that no
// longer reaches the peer. A SIGBUS outside every registered mapping goes to the previous handler
// (or ends the process as before). At most kGuardedMappings mappings are guarded at once.
inline constexpr std::size_t kGuardedMappings = 64;

// Non-RT. Registers [base, base + bytes) (installs the handler on first use); returns a slot for
// unguard_mapping()/mapping_faults(), or -1 when every slot is taken (the mapping is unguarded).
[[nodiscard]] int guard_mapping(void* base, std::size_t bytes) noexcept;
// Before munmap. A slot of -1 is ignored.
void unguard_mapping(int slot) noexcept;
// SIGBUS faults absorbed in that mapping; 0 for -1. RT-safe (one relaxed load).
[[nodiscard]] std::uint64_t mapping_faults(int slot) noexcept;

}  // namespace teleassist::ipc
