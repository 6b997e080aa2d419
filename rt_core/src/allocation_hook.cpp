// Weak reference to the counting allocator's counter (allocation_hook.hpp): the symbol is
// resolved when teleassist::counting_allocator or the test support is linked, else it is null.
#include "teleassist/rt_core/allocation_hook.hpp"

extern "C" __attribute__((weak)) std::uint64_t teleassist_thread_allocation_count() noexcept;

namespace teleassist::rt_core {

bool allocation_counting_available() noexcept {
  return &teleassist_thread_allocation_count != nullptr;
}

std::uint64_t thread_allocation_count() noexcept {
  return allocation_counting_available() ? teleassist_thread_allocation_count() : 0;
}

}  // namespace teleassist::rt_core
