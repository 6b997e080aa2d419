// AllocationCounter on top of the project's counting allocator
// (rt_core/alloc_hook/counting_allocator.cpp, linked into every test binary through
// teleassist_test_support): the counter is the calling thread's allocation count, so tests and
// teleassist-rt count allocations the same way.
#include "alloc_counter.hpp"

#include "teleassist/rt_core/allocation_hook.hpp"

namespace teleassist::test {

AllocationCounter::AllocationCounter() noexcept
    : start_(static_cast<std::size_t>(teleassist_thread_allocation_count())) {}

AllocationCounter::~AllocationCounter() = default;

std::size_t AllocationCounter::count() const noexcept {
  return static_cast<std::size_t>(teleassist_thread_allocation_count()) - start_;
}

}  // namespace teleassist::test
