// The counting allocator (allocation_hook.hpp): replaces the malloc family and the global
// operator new/delete of the program that links it, counts every allocation per thread and
// forwards to glibc's own __libc_* entry points. Linked into teleassist-rt and the benchmarks
// (teleassist::counting_allocator) and into every test binary (teleassist_test_support), never
// into a library. Counting costs one thread-local increment per allocation.
#include <cerrno>
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <new>

#include "teleassist/rt_core/allocation_hook.hpp"

// NOLINTBEGIN(bugprone-reserved-identifier): glibc's own allocator entry points
extern "C" {
void* __libc_malloc(std::size_t size);
void* __libc_calloc(std::size_t count, std::size_t size);
void* __libc_realloc(void* ptr, std::size_t size);
void* __libc_memalign(std::size_t alignment, std::size_t size);
void* __libc_valloc(std::size_t size);
void* __libc_pvalloc(std::size_t size);
void __libc_free(void* ptr);
}
// NOLINTEND(bugprone-reserved-identifier)

namespace {
thread_local std::uint64_t thread_allocations = 0;
}  // namespace

extern "C" std::uint64_t teleassist_thread_allocation_count() noexcept {
  return thread_allocations;
}

#if defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
#define TELEASSIST_SANITIZER_MALLOC 1
#endif
#endif
#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
#define TELEASSIST_SANITIZER_MALLOC 1
#endif

#if !defined(TELEASSIST_SANITIZER_MALLOC)
// Under sanitizers (their own malloc) only operator new is counted.
extern "C" {
void* malloc(std::size_t size) {
  ++thread_allocations;
  return __libc_malloc(size);
}
void* calloc(std::size_t count, std::size_t size) {
  ++thread_allocations;
  return __libc_calloc(count, size);
}
void* realloc(void* ptr, std::size_t size) {
  ++thread_allocations;
  return __libc_realloc(ptr, size);
}
void free(void* ptr) {
  __libc_free(ptr);
}
// The aligned family: without these a posix_memalign (Eigen's aligned allocator can use it,
// so can libstdc++ and DDS) on the RT thread would go uncounted.
int posix_memalign(void** out, std::size_t alignment, std::size_t size) {
  // POSIX: a power of two multiple of sizeof(void*), else EINVAL; *out untouched on failure.
  if (alignment < sizeof(void*) || (alignment & (alignment - 1)) != 0) return EINVAL;
  ++thread_allocations;
  void* p = __libc_memalign(alignment, size);
  if (p == nullptr) return ENOMEM;
  *out = p;
  return 0;
}
void* aligned_alloc(std::size_t alignment, std::size_t size) {
  ++thread_allocations;
  return __libc_memalign(alignment, size);
}
void* memalign(std::size_t alignment, std::size_t size) {
  ++thread_allocations;
  return __libc_memalign(alignment, size);
}
void* valloc(std::size_t size) {
  ++thread_allocations;
  return __libc_valloc(size);
}
void* pvalloc(std::size_t size) {
  ++thread_allocations;
  return __libc_pvalloc(size);
}
}
#endif

void* operator new(std::size_t size) {
  ++thread_allocations;
  void* p = __libc_malloc(size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t size) {
  return operator new(size);
}
void* operator new(std::size_t size, const std::nothrow_t& /*unused*/) noexcept {
  ++thread_allocations;
  return __libc_malloc(size == 0 ? 1 : size);
}
void* operator new[](std::size_t size, const std::nothrow_t& tag) noexcept {
  return operator new(size, tag);
}
void* operator new(std::size_t size, std::align_val_t align) {
  ++thread_allocations;
  void* p = __libc_memalign(static_cast<std::size_t>(align), size == 0 ? 1 : size);
  if (p == nullptr) throw std::bad_alloc();
  return p;
}
void* operator new[](std::size_t size, std::align_val_t align) {
  return operator new(size, align);
}
void operator delete(void* p) noexcept {
  __libc_free(p);
}
void operator delete[](void* p) noexcept {
  __libc_free(p);
}
void operator delete(void* p, std::size_t /*unused*/) noexcept {
  __libc_free(p);
}
void operator delete[](void* p, std::size_t /*unused*/) noexcept {
  __libc_free(p);
}
void operator delete(void* p, std::align_val_t /*unused*/) noexcept {
  __libc_free(p);
}
void operator delete[](void* p, std::align_val_t /*unused*/) noexcept {
  __libc_free(p);
}
void operator delete(void* p, std::size_t /*unused*/, std::align_val_t /*unused*/) noexcept {
  __libc_free(p);
}
void operator delete[](void* p, std::size_t /*unused*/, std::align_val_t /*unused*/) noexcept {
  __libc_free(p);
}
