#include "covernet/model/allocation_counter.hpp"

#include <cstring>
#include <mutex>
#include <stdexcept>
#include <unordered_map>

#include <c10/core/CPUAllocator.h>
#include <c10/core/impl/alloc_cpu.h>
#include <torch/version.h>

namespace covernet::model {

namespace {

std::atomic<std::int64_t> g_live{0}, g_peak{0};
std::atomic<bool> g_installed{false};
// The size of each block handed out, to count its free. The blocks come from c10's own
// CPU allocation functions (what the default allocator uses), so that data and context
// are the same pointer: libtorch's raw_allocate() relies on that.
std::mutex g_mutex;
std::unordered_map<void*, std::int64_t> g_sizes;

void release(void* data) {
  if (data == nullptr) return;
  {
    const std::lock_guard<std::mutex> lock(g_mutex);
    const auto it = g_sizes.find(data);
    if (it != g_sizes.end()) {
      g_live -= it->second;
      g_sizes.erase(it);
    }
  }
  c10::free_cpu(data);
}

class Counting final : public c10::Allocator {
 public:
#if TORCH_VERSION_MAJOR >= 2
  c10::DataPtr allocate(std::size_t n) override { return counted(n); }
#else
  c10::DataPtr allocate(std::size_t n) const override { return counted(n); }
#endif
#if TORCH_VERSION_MAJOR > 2 || (TORCH_VERSION_MAJOR == 2 && TORCH_VERSION_MINOR >= 3)
  void copy_data(void* dest, const void* src, std::size_t count) const override { std::memcpy(dest, src, count); }
#endif
  c10::DeleterFnPtr raw_deleter() const override { return &release; }

 private:
  static c10::DataPtr counted(std::size_t n) {
    void* data = c10::alloc_cpu(n);
    {
      const std::lock_guard<std::mutex> lock(g_mutex);
      g_sizes[data] = static_cast<std::int64_t>(n);
    }
    const std::int64_t live = g_live += static_cast<std::int64_t>(n);
    std::int64_t peak = g_peak.load();
    while (live > peak && !g_peak.compare_exchange_weak(peak, live)) {
    }
    return {data, data, &release, c10::Device(c10::DeviceType::CPU)};
  }
};

// One for the process's lifetime: blocks it handed out may be freed after the counter
// is gone, through release().
Counting g_counting;

constexpr std::uint8_t kPriority = 255;  // above libtorch's default registration

}  // namespace

CpuAllocationCounter::CpuAllocationCounter() {
  if (g_installed.exchange(true)) throw std::logic_error("CpuAllocationCounter: one at a time");
  previous_ = c10::GetCPUAllocator();
  g_live = 0;
  g_peak = 0;
  c10::SetCPUAllocator(&g_counting, kPriority);
}

CpuAllocationCounter::~CpuAllocationCounter() {
  c10::SetCPUAllocator(previous_, kPriority);
  g_installed = false;
}

std::int64_t CpuAllocationCounter::live_bytes() const { return g_live.load(); }
std::int64_t CpuAllocationCounter::peak_bytes() const { return g_peak.load(); }
void CpuAllocationCounter::reset_peak() { g_peak = g_live.load(); }

}  // namespace covernet::model
