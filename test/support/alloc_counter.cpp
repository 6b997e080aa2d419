#include "alloc_counter.hpp"

#include <cstdint>
#include <cstdlib>
#include <new>

// glibc exports its allocator under __libc_* names, so the replacements below can count and
// forward without recursion (the reserved names are glibc's own).
// NOLINTBEGIN(bugprone-reserved-identifier)
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void __libc_free(void* ptr);
}
// NOLINTEND(bugprone-reserved-identifier)

namespace {
thread_local int armed_depth = 0;
thread_local std::size_t armed_allocations = 0;
thread_local std::uint64_t thread_allocations = 0;  // armed or not

void note_allocation() noexcept {
  ++thread_allocations;
  if (armed_depth > 0) {
    ++armed_allocations;
  }
}
}  // namespace

// The counter rt_core's allocation_hook.hpp looks for (a weak reference there), so the RT loop
// can report allocations after start in test binaries too.
extern "C" std::uint64_t teleassist_thread_allocation_count() noexcept {
  return thread_allocations;
}

namespace teleassist::test {
std::size_t allocations_while_armed() noexcept {
  return armed_allocations;
}
AllocationCounter::AllocationCounter() noexcept : start_(armed_allocations) {
  ++armed_depth;
}
AllocationCounter::~AllocationCounter() {
  --armed_depth;
}
std::size_t AllocationCounter::count() const noexcept {
  return armed_allocations - start_;
}
}  // namespace teleassist::test

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define TELEASSIST_SANITIZER_MALLOC 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TELEASSIST_SANITIZER_MALLOC 1
#endif

#if !defined(TELEASSIST_SANITIZER_MALLOC)
// Sanitizers install their own malloc; under them only operator new is counted.
extern "C" {
void* malloc(std::size_t size) {
  note_allocation();
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  note_allocation();
  return __libc_calloc(count, size);
}
void* realloc(void* ptr, std::size_t size) {
  note_allocation();
  return __libc_realloc(ptr, size);
}
void free(void* ptr) {
  __libc_free(ptr);
}
}
#endif

void* operator new(std::size_t size) {
  note_allocation();
  void* p = std::malloc(size == 0 ? 1 : size);
  if (p == nullptr) {
    throw std::bad_alloc();
  }
  return p;
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void* operator new(std::size_t size, const std::nothrow_t& /*unused*/) noexcept {
  note_allocation();
  return std::malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
}
void* operator new(std::size_t size, std::align_val_t align) {
  note_allocation();
  void* p = __libc_memalign(static_cast<std::size_t>(align), size == 0 ? 1 : size);
  if (p == nullptr) {
    throw std::bad_alloc();
  }
  return p;
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return operator new(size, align);
}
void operator delete(void* p) noexcept {
  std::free(p);
}
void operator delete[](void* p) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t /*unused*/) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t /*unused*/) noexcept {
  std::free(p);
}
void operator delete(void* p, std::align_val_t /*unused*/) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::align_val_t /*unused*/) noexcept {
  std::free(p);
}
void operator delete(void* p, std::size_t /*unused*/, std::align_val_t /*unused*/) noexcept {
  std::free(p);
}
void operator delete[](void* p, std::size_t /*unused*/, std::align_val_t /*unused*/) noexcept {
  std::free(p);
}
