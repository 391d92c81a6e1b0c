// tuneAllocatorForInference (include/sterling/model/torch_cost_model.hpp): after it, a block of the
// size of a costmap forward's activations comes from the heap instead of a fresh mmap, and its
// pages stay mapped for the next frame after it is freed. Not run under the sanitizers (ASan
// replaces malloc, so glibc's statistics would not describe it). And limitBlasThreads, the other
// process-wide setting the model loader applies: OpenBLAS's pool held to one thread.
#include <dlfcn.h>
#include <gtest/gtest.h>
#include <malloc.h>

#include <cstdlib>
#include <cstring>

#include "sterling/model/torch_cost_model.hpp"

namespace {

// Bytes glibc currently holds in mmapped chunks (one per block above the mmap threshold).
std::size_t mmappedBytes() { return mallinfo2().hblkhd; }

// A 48 MiB block, written so that its pages exist, freed after measuring; returns the growth of
// mmapped bytes while it was held. 48 MiB is above the most glibc's dynamic threshold ever rises to
// by itself (32 MiB on 64-bit), so with the defaults it is always a fresh mmap, whatever ran before.
constexpr std::size_t kBlock = 48u << 20;
std::size_t mmappedGrowthOfBlock() {
  const std::size_t before = mmappedBytes();
  auto* p = static_cast<char*>(std::malloc(kBlock));
  EXPECT_NE(p, nullptr);
  std::memset(p, 1, kBlock);
  asm volatile("" : : "r"(p) : "memory");  // the block escapes: the compiler may not drop malloc/free
  const std::size_t during = mmappedBytes();
  std::free(p);
  return during > before ? during - before : 0;
}

}  // namespace

TEST(AllocatorTuning, ActivationSizedBlocksComeFromTheHeapAfterTuning) {
  // glibc's defaults: the block is its own mmap, each time.
  EXPECT_GE(mmappedGrowthOfBlock(), kBlock);
  EXPECT_GE(mmappedGrowthOfBlock(), kBlock);
  ASSERT_TRUE(sterling::model::tuneAllocatorForInference());
  EXPECT_EQ(mmappedGrowthOfBlock(), 0u);
  // Freed, the block's pages stay with the process (trim threshold 256 MiB): the next frame's
  // block of the same size reuses them, the heap does not shrink between frames.
  const std::size_t arena_before = mallinfo2().arena;
  EXPECT_EQ(mmappedGrowthOfBlock(), 0u);
  EXPECT_GE(mallinfo2().arena, arena_before);
}

TEST(AllocatorTuning, RefusesValuesMalloptCannotTake) {
  sterling::model::AllocatorTuning too_big;
  too_big.mmap_threshold = std::size_t(1) << 40;
  EXPECT_FALSE(sterling::model::tuneAllocatorForInference(too_big));
}

namespace {

// OpenBLAS's own view of its pool (-1 where the process has no OpenBLAS).
int openblasThreads() {
  void* sym = dlsym(RTLD_DEFAULT, "openblas_get_num_threads");
  return sym ? reinterpret_cast<int (*)()>(sym)() : -1;
}

}  // namespace

TEST(BlasThreads, TheModelLoadersBlasIsOpenBlasAndItsPoolIsHeldToOneThread) {
  // This binary links libtorch -> libblas.so.3 -> libopenblas.so.0, as the nodelets do: on Debian
  // that is OpenBLAS (a BLAS without the symbol would make this test, not the product, fail).
  ASSERT_GE(openblasThreads(), 1) << "no OpenBLAS in the process";
  ASSERT_TRUE(sterling::model::limitBlasThreads(1));
  EXPECT_EQ(openblasThreads(), 1);
  EXPECT_TRUE(sterling::model::limitBlasThreads(1));  // idempotent
  EXPECT_EQ(openblasThreads(), 1);
}

TEST(BlasThreads, RefusesFewerThanOneThread) {
  ASSERT_TRUE(sterling::model::limitBlasThreads(1));
  EXPECT_FALSE(sterling::model::limitBlasThreads(0));
  EXPECT_FALSE(sterling::model::limitBlasThreads(-3));
  EXPECT_EQ(openblasThreads(), 1);
}
