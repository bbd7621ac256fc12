#pragma once
// Hints to the kernel about large buffers of the table loader.
//
// advise_huge_pages asks for transparent huge pages behind a large buffer about to be filled (a reserved
// vector's capacity, a hash table): trainval's annotation table, its token index and their
// kin are ~300 MB written once, and at 4 KiB a page that was ~70k page faults, ~15% of the
// load. With THP in "madvise" mode (the usual default) nothing else asks for them. Only
// the 2 MiB pages wholly inside the buffer are advised, and only those touched become
// resident, so an over-reserved capacity still costs address space alone (at most 2 MiB
// more per buffer). A hint: where THP is off, or not Linux, nothing changes.

#include <cstddef>
#include <cstdint>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace covernet::data::nuscenes::detail {

inline void advise_huge_pages(const void* data, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
  constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t from = (begin + kHuge - 1) & ~(kHuge - 1);
  const std::uintptr_t to = (begin + bytes) & ~(kHuge - 1);
  if (to > from) ::madvise(reinterpret_cast<void*>(from), to - from, MADV_HUGEPAGE);
#else
  (void)data;
  (void)bytes;
#endif
}

// Hands back the whole 4 KiB pages inside [data, data + bytes) of a buffer whose bytes
// there will not be read again (a part already copied out): they read as zeros if they
// are, and the buffer stays valid to free. Only for trivially destructible contents.
inline void release_pages(const void* data, std::size_t bytes) {
#if defined(__linux__)
  constexpr std::uintptr_t kPage = 4096;
  const auto begin = reinterpret_cast<std::uintptr_t>(data);
  const std::uintptr_t from = (begin + kPage - 1) & ~(kPage - 1);
  const std::uintptr_t to = (begin + bytes) & ~(kPage - 1);
  if (to > from) ::madvise(reinterpret_cast<void*>(from), to - from, MADV_DONTNEED);
#else
  (void)data;
  (void)bytes;
#endif
}

}  // namespace covernet::data::nuscenes::detail
