#pragma once
// Keeping freed tensor memory in the process, for libtorch on the CPU.
//
// A training step frees and allocates the same activation and gradient buffers, tens of
// MB each, every step. With glibc's default settings those blocks go back to the kernel
// when freed (heap trimming above M_TRIM_THRESHOLD, and mmap'd chunks unmapped), so the
// next step page-faults and zeroes them again: a ResNet-18 training step took 1.7 times
// as long as with the settings below (`build/bench/train_bench --case resnet18:200
// --batch 16 --compare-malloc`, docs/training.md).
//
// keep_freed_tensor_memory() sets, through mallopt:
//   - M_MMAP_THRESHOLD 32 MiB (glibc's largest): blocks up to that come from the heap;
//   - M_TRIM_THRESHOLD 1 GiB: the heap is shrunk only when that much at its top is free;
//   - M_TOP_PAD 64 MiB: the heap grows in steps of at least that.
// The cost is resident memory: the process keeps up to about 1 GiB it has freed, per
// malloc arena, for reuse, instead of returning it at once. Peak memory is unchanged.
// Process-wide and idempotent. The CLI and the benches call
// keep_freed_tensor_memory_unless_environment_tunes_malloc(std::getenv) at start; a library
// user calls one of the two once before training or inference if they want the same.

#include <functional>

namespace covernet::core {

// True when glibc accepted all three settings; false on other C libraries (nothing is
// changed there) and where malloc is replaced (a sanitizer, tcmalloc).
bool keep_freed_tensor_memory();

// The same settings as a GLIBC_TUNABLES value, for a child process (a PyTorch-Python
// baseline timed against covernet's step gets the same allocator).
inline constexpr const char* kKeepFreedTensorMemoryTunables =
    "glibc.malloc.mmap_threshold=33554432:glibc.malloc.trim_threshold=1073741824:glibc.malloc.top_pad=67108864";

// Whether the environment `lookup` reads (getenv's contract: null when unset) already
// chooses malloc's behaviour, so that keep_freed_tensor_memory should not override it:
// GLIBC_TUNABLES naming a glibc.malloc tunable, any of MALLOC_MMAP_THRESHOLD_,
// MALLOC_TRIM_THRESHOLD_, MALLOC_TOP_PAD_, MALLOC_MMAP_MAX_, or COVERNET_DEFAULT_MALLOC=1
// (glibc's defaults, unchanged).
bool environment_tunes_malloc(const std::function<const char*(const char*)>& lookup);

// The rule every covernet program follows: keep_freed_tensor_memory() unless
// environment_tunes_malloc(lookup). True when the settings were applied (false where the
// environment chose, or where keep_freed_tensor_memory() returns false).
bool keep_freed_tensor_memory_unless_environment_tunes_malloc(
    const std::function<const char*(const char*)>& lookup);

}  // namespace covernet::core
