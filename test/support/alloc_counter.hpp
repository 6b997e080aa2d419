#pragma once
// Malloc-counting for RT-safety tests: every test binary links the counting allocator (a
// replacement of the malloc family and the global operator new/delete); an AllocationCounter
// counts the allocations made by this thread during its lifetime. Used to prove that RT-path
// code allocates nothing.
#include <cstddef>

namespace teleassist::test {

class AllocationCounter {
 public:
  AllocationCounter() noexcept;
  ~AllocationCounter();
  AllocationCounter(const AllocationCounter&) = delete;
  AllocationCounter& operator=(const AllocationCounter&) = delete;
  AllocationCounter(AllocationCounter&&) = delete;
  AllocationCounter& operator=(AllocationCounter&&) = delete;
  // Allocations since construction.
  [[nodiscard]] std::size_t count() const noexcept;

 private:
  std::size_t start_;
};

}  // namespace teleassist::test
