#pragma once
// The shared-memory layout of a `shm:` CAN bus segment (ShmCanPort). Public so that the header
// fuzz target and the crash tests can build and damage segments; drivers use ShmCanPort.
//
//   Header (versioned, fixed size) | Slot[capacity]
// Every field that changes after creation is a lock-free std::atomic (checked below), so the
// segment is shared between processes without locks.

#include <atomic>
#include <cstddef>
#include <cstdint>

#include "teleassist/drivers/can_frame.hpp"
#include "teleassist/drivers/shm_can_port.hpp"

namespace teleassist::drivers::shm_can {

inline constexpr std::size_t kFrameWords = sizeof(CanFrame) / 8;
static_assert(sizeof(CanFrame) % 8 == 0);
static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
static_assert(std::atomic<std::int64_t>::is_always_lock_free);
static_assert(std::atomic<std::int32_t>::is_always_lock_free);

// slot.seq: 0 = never written; s + 1 = holds bus frame s;
// kWriting | generation << 55 | endpoint << 48 | (s + 1) while endpoint writes frame s. The
// generation (low 8 bits of Endpoint::generation) tells a dead writer's half-written slot from
// one of the process that took over its table entry.
inline constexpr std::uint64_t kWriting = 1ULL << 63;
inline constexpr std::uint64_t kSeqMask = (1ULL << 48) - 1;
inline constexpr unsigned kWriterShift = 48;
inline constexpr std::uint64_t kWriterMask = 0x7F;
inline constexpr unsigned kGenerationShift = 55;
inline constexpr std::uint64_t kGenerationMask = 0xFF;
// slot.meta: sender endpoint (low 8 bits) | kToAll (error frames injected for everyone).
inline constexpr std::uint64_t kToAll = 1ULL << 8;
inline constexpr std::uint64_t kNoSender = 0xFF;

// Liveness of entry i is the OFD lock on byte i of the segment file (ipc::try_lock_byte), held
// by the attached process; the PID is informational.
struct alignas(64) Endpoint {
  std::atomic<std::int32_t> pid{0};  // 0 = free
  std::atomic<std::uint32_t> generation{0};
  std::atomic<std::int64_t> heartbeat_ns{0};
  std::atomic<std::uint32_t> reserving{0};  // 1 while reserving a slot, until it is marked
};

struct alignas(64) Slot {
  std::atomic<std::uint64_t> seq{0};
  std::atomic<std::uint64_t> meta{0};
  std::atomic<std::int64_t> sent_ns{0};
  std::atomic<std::int64_t> visible_ns{0};
  std::atomic<std::uint64_t> words[kFrameWords];
};

struct Header {
  std::atomic<std::uint64_t> magic{0};  // written last by the creator
  std::uint32_t abi_version = 0;
  std::uint32_t header_bytes = 0;
  std::uint32_t slot_bytes = 0;
  std::uint32_t capacity = 0;  // slots, power of two
  std::uint32_t max_endpoints = 0;
  std::int32_t creator_pid = 0;
  std::int64_t bitrate_bps = 0;
  std::int64_t data_bitrate_bps = 0;
  std::int64_t budget_period_ns = 0;
  alignas(64) std::atomic<std::uint64_t> head{0};        // frames reserved so far
  alignas(64) std::atomic<std::int64_t> position_ns{0};  // the budget's wire time line
  std::atomic<std::int64_t> wire_time_ns{0};
  std::atomic<std::uint64_t> tx_delayed{0};
  std::atomic<std::uint32_t> state{0};       // CanBusState
  std::atomic<std::int64_t> bus_off_ns{-1};  // last set_bus_state(bus_off)
  alignas(64) Endpoint endpoints[ShmCanPort::kMaxEndpoints];
};

}  // namespace teleassist::drivers::shm_can
