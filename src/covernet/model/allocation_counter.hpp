#pragma once
// Counts the bytes libtorch allocates on the CPU while an object of this class lives: the
// live total and its peak. It wraps the CPU allocator libtorch uses (c10::SetCPUAllocator)
// and puts the previous one back when destroyed. For checking memory estimates
// (activation_memory.hpp) in tests and benchmarks: one counter at a time, in a process
// that does not otherwise replace the CPU allocator.

#include <atomic>
#include <cstdint>

namespace c10 {
struct Allocator;
}

namespace covernet::model {

class CpuAllocationCounter {
 public:
  CpuAllocationCounter();
  ~CpuAllocationCounter();
  CpuAllocationCounter(const CpuAllocationCounter&) = delete;
  CpuAllocationCounter& operator=(const CpuAllocationCounter&) = delete;

  // Bytes allocated through the counter and not yet freed (frees of memory allocated
  // before the counter was made are not seen).
  std::int64_t live_bytes() const;
  // The highest live_bytes() since construction or the last reset_peak().
  std::int64_t peak_bytes() const;
  void reset_peak();

 private:
  c10::Allocator* previous_ = nullptr;
};

}  // namespace covernet::model
