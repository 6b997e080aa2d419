// The counting allocator (allocation_hook.hpp): every way the C library hands out heap memory is
// counted — the aligned family (posix_memalign, aligned_alloc, memalign, valloc, pvalloc)
// included, which went uncounted before — and posix_memalign keeps its error contract.
#include "teleassist/rt_core/allocation_hook.hpp"

#include <gtest/gtest.h>
#include <malloc.h>

#include <cerrno>
#include <cstdint>
#include <cstdlib>

namespace teleassist::rt_core {
namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitizerMalloc = true;  // the sanitizer's malloc: only operator new is counted
#else
constexpr bool kSanitizerMalloc = false;
#endif

// Called through volatile pointers: the compiler may not drop an allocation it can see freed.
void* (*volatile g_aligned_alloc)(std::size_t, std::size_t) = &aligned_alloc;
void* (*volatile g_memalign)(std::size_t, std::size_t) = &memalign;
void* (*volatile g_valloc)(std::size_t) = &valloc;
void* (*volatile g_pvalloc)(std::size_t) = &pvalloc;
int (*volatile g_posix_memalign)(void**, std::size_t, std::size_t) = &posix_memalign;

TEST(CountingAllocator, CountsTheAlignedFamily) {
  if (kSanitizerMalloc) GTEST_SKIP() << "sanitizer malloc: the C allocation family is not ours";
  ASSERT_TRUE(allocation_counting_available());
  const std::uint64_t before = thread_allocation_count();
  void* p = nullptr;
  ASSERT_EQ(g_posix_memalign(&p, 64, 100), 0);
  std::free(p);
  std::free(g_aligned_alloc(64, 128));
  std::free(g_memalign(32, 100));
  std::free(g_valloc(100));
  std::free(g_pvalloc(100));
  EXPECT_EQ(thread_allocation_count() - before, 5U);
}

TEST(CountingAllocator, PosixMemalignRefusesABadAlignment) {
  if (kSanitizerMalloc) GTEST_SKIP() << "sanitizer malloc";
  void* p = &p;
  EXPECT_EQ(g_posix_memalign(&p, 3, 100), EINVAL);
  EXPECT_EQ(p, static_cast<void*>(&p));  // untouched on failure
  void* q = nullptr;
  ASSERT_EQ(g_posix_memalign(&q, 4096, 10), 0);
  EXPECT_EQ(reinterpret_cast<std::uintptr_t>(q) % 4096, 0U);
  std::free(q);
}

}  // namespace
}  // namespace teleassist::rt_core
