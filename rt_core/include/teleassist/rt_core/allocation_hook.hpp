#pragma once
// Allocation counting for the RT loop's "allocations after start" [DESIGN §4]. glibc keeps no
// allocation counter (mallinfo2() only shows bytes in use, so an allocation freed within the
// cycle would be invisible), so a program that wants the count links a counting allocator: a
// replacement of malloc/calloc/realloc/aligned allocation and operator new that increments a
// per-thread counter and forwards to glibc's __libc_* functions. teleassist-rt and the
// benchmarks link `teleassist::counting_allocator` (rt_core/alloc_hook/); the test binaries link
// the same allocator through teleassist_test_support. Without either, counting is
// unavailable and the statistics say so instead of reporting 0.

#include <cstdint>

// Defined (strongly) by the counting allocator: allocations made by the calling thread so far.
extern "C" std::uint64_t teleassist_thread_allocation_count() noexcept;

namespace teleassist::rt_core {

// Whether a counting allocator is linked into this program.
[[nodiscard]] bool allocation_counting_available() noexcept;
// RT-safe (a thread-local read). Allocations by the calling thread so far; 0 when unavailable.
[[nodiscard]] std::uint64_t thread_allocation_count() noexcept;

}  // namespace teleassist::rt_core
