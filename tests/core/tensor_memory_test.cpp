#include "covernet/core/tensor_memory.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <map>
#include <string>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace covernet::core {
namespace {

#if defined(__SANITIZE_ADDRESS__)
constexpr bool kMallocReplaced = true;  // ASan's malloc ignores mallopt and mallinfo
#else
constexpr bool kMallocReplaced = false;
#endif

// glibc's defaults serve a 24 MiB block by mmap (threshold 128 KiB until a larger mmap'd
// block is freed) and unmap it on free. Kept, it comes from the heap and stays there.
TEST(TensorMemory, BlocksOfTensorSizeComeFromTheHeapAndStayThereWhenFreed) {
#if !defined(__GLIBC__)
  GTEST_SKIP() << "glibc only";
#else
  if (kMallocReplaced) GTEST_SKIP() << "malloc is replaced by the sanitizer";
  ASSERT_TRUE(keep_freed_tensor_memory());
  ASSERT_TRUE(keep_freed_tensor_memory()) << "idempotent";
  constexpr std::size_t kBytes = 24u << 20;
  const struct mallinfo2 before = mallinfo2();
  auto* block = static_cast<char*>(std::malloc(kBytes));
  ASSERT_NE(block, nullptr);
  std::memset(block, 1, kBytes);
  const struct mallinfo2 held = mallinfo2();
  EXPECT_EQ(held.hblkhd, before.hblkhd) << "not mmap'd";
  EXPECT_GE(held.uordblks, before.uordblks + kBytes) << "served by the heap";
  std::free(block);
  const struct mallinfo2 after = mallinfo2();
  EXPECT_GE(after.arena, held.arena) << "the heap was not trimmed back to the kernel";
  EXPECT_GE(after.fordblks, kBytes) << "the freed block is kept for reuse";
#endif
}

bool tunes(const std::map<std::string, std::string>& env) {
  return environment_tunes_malloc([&](const char* name) -> const char* {
    const auto it = env.find(name);
    return it == env.end() ? nullptr : it->second.c_str();
  });
}

TEST(TensorMemory, AMallocChosenByTheEnvironmentIsLeftAlone) {
  EXPECT_FALSE(tunes({}));
  EXPECT_FALSE(tunes({{"PATH", "/usr/bin"}, {"GLIBC_TUNABLES", "glibc.rtld.optional_static_tls=512"}}));
  EXPECT_TRUE(tunes({{"GLIBC_TUNABLES", "glibc.rtld.nns=2:glibc.malloc.trim_threshold=0"}}));
  EXPECT_TRUE(tunes({{"MALLOC_TRIM_THRESHOLD_", "0"}}));
  EXPECT_TRUE(tunes({{"MALLOC_MMAP_THRESHOLD_", "131072"}}));
  EXPECT_TRUE(tunes({{"MALLOC_TOP_PAD_", "0"}}));
  EXPECT_TRUE(tunes({{"MALLOC_MMAP_MAX_", "0"}}));
  EXPECT_FALSE(tunes({{"MALLOC_TOP_PAD_", ""}})) << "set but empty is unset";
  EXPECT_TRUE(tunes({{"COVERNET_DEFAULT_MALLOC", "1"}}));
  EXPECT_FALSE(tunes({{"COVERNET_DEFAULT_MALLOC", "0"}}));
}

TEST(TensorMemory, TheSettingsAreAppliedOnlyWhereTheEnvironmentLeavesMallocAlone) {
  auto lookup_of = [](const std::map<std::string, std::string>& env) {
    return [env](const char* name) -> const char* {
      const auto it = env.find(name);
      return it == env.end() ? nullptr : it->second.c_str();
    };
  };
  EXPECT_FALSE(keep_freed_tensor_memory_unless_environment_tunes_malloc(lookup_of({{"COVERNET_DEFAULT_MALLOC", "1"}})));
  EXPECT_FALSE(keep_freed_tensor_memory_unless_environment_tunes_malloc(lookup_of({{"MALLOC_TOP_PAD_", "0"}})));
#if defined(__GLIBC__)
  if (kMallocReplaced) GTEST_SKIP() << "malloc is replaced by the sanitizer";
  EXPECT_TRUE(keep_freed_tensor_memory_unless_environment_tunes_malloc(lookup_of({})));
#endif
}

}  // namespace
}  // namespace covernet::core
