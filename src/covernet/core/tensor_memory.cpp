#include "covernet/core/tensor_memory.hpp"

#include <cstdlib>  // defines __GLIBC__ where the C library is glibc
#include <string_view>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

namespace covernet::core {

bool keep_freed_tensor_memory() {
#if defined(__GLIBC__)
  constexpr int kMiB = 1024 * 1024;
  // mallopt returns 1 on success. Each call is independent; all three are attempted.
  const bool mmap_ok = mallopt(M_MMAP_THRESHOLD, 32 * kMiB) == 1;
  const bool trim_ok = mallopt(M_TRIM_THRESHOLD, 1024 * kMiB) == 1;
  const bool pad_ok = mallopt(M_TOP_PAD, 64 * kMiB) == 1;
  return mmap_ok && trim_ok && pad_ok;
#else
  return false;
#endif
}

bool environment_tunes_malloc(const std::function<const char*(const char*)>& lookup) {
  auto set = [&](const char* name) {
    const char* v = lookup(name);
    return v != nullptr && *v != '\0';
  };
  const char* tunables = lookup("GLIBC_TUNABLES");
  if (tunables != nullptr && std::string_view(tunables).find("glibc.malloc.") != std::string_view::npos) return true;
  for (const char* name : {"MALLOC_MMAP_THRESHOLD_", "MALLOC_TRIM_THRESHOLD_", "MALLOC_TOP_PAD_", "MALLOC_MMAP_MAX_"}) {
    if (set(name)) return true;
  }
  const char* opt_out = lookup("COVERNET_DEFAULT_MALLOC");
  return opt_out != nullptr && std::string_view(opt_out) == "1";
}

bool keep_freed_tensor_memory_unless_environment_tunes_malloc(
    const std::function<const char*(const char*)>& lookup) {
  return !environment_tunes_malloc(lookup) && keep_freed_tensor_memory();
}

}  // namespace covernet::core
