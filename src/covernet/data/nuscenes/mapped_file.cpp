#include "covernet/data/nuscenes/detail/mapped_file.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cstdint>
#include <cstring>
#include <mutex>
#include <string>

#include "covernet/core/error.hpp"

namespace covernet::data::nuscenes {

namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw InputError(located(path.string(), what + ": " + std::strerror(errno)));
}

// The live mappings the SIGBUS handler answers for. A fixed table of atomics, because
// the handler may run at any moment on any thread and can neither lock nor allocate.
// A slot is claimed (kClaimed) before its fields are written and published (kLive) after;
// the handler reads only kLive slots.
struct GuardSlot {
  static constexpr int kFree = 0, kClaimed = 1, kLive = 2;
  std::atomic<int> state{kFree};
  std::atomic<std::uintptr_t> begin{0}, end{0};
  std::atomic<std::atomic<bool>*> faulted{nullptr};
};
// More files mapped at once than this (64 concurrent loads) go unguarded: a truncation
// under one of them is then the SIGBUS it always was.
std::array<GuardSlot, 64> g_slots;

// The handler is installed while at least one mapping is live and the previous one put
// back after the last: a process that is not reading tables keeps its own SIGBUS
// disposition (a runtime's crash reporter, a sanitizer's handler, the default core dump).
std::mutex g_install_mutex;
int g_live = 0;                   // guarded mappings, under g_install_mutex
struct sigaction g_previous {};   // written before our handler is installed
std::uintptr_t g_page_size = 4096;

void on_sigbus(int sig, siginfo_t* info, void* context) {
  const auto addr = reinterpret_cast<std::uintptr_t>(info->si_addr);
  for (GuardSlot& s : g_slots) {
    if (s.state.load(std::memory_order_acquire) != GuardSlot::kLive) continue;
    if (addr < s.begin.load(std::memory_order_relaxed) || addr >= s.end.load(std::memory_order_relaxed)) continue;
    // A page of zeros over the vanished one; the faulting read is retried on it.
    // (mmap is a plain system call on Linux, safe in a handler.)
    void* page = reinterpret_cast<void*>(addr & ~(g_page_size - 1));
    if (::mmap(page, g_page_size, PROT_READ, MAP_PRIVATE | MAP_ANONYMOUS | MAP_FIXED, -1, 0) != MAP_FAILED) {
      s.faulted.load(std::memory_order_relaxed)->store(true, std::memory_order_relaxed);
      return;
    }
    break;
  }
  // Not one of ours (or the zero page could not be mapped): what would have happened
  // without us.
  if ((g_previous.sa_flags & SA_SIGINFO) && g_previous.sa_sigaction) {
    g_previous.sa_sigaction(sig, info, context);
  } else if (g_previous.sa_handler != SIG_DFL && g_previous.sa_handler != SIG_IGN) {
    g_previous.sa_handler(sig);
  } else {
    // The default action (a SIGBUS for a fault cannot be ignored): put it back and let
    // the signal, pending until this handler returns, kill the process as it would have.
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    ::sigemptyset(&dfl.sa_mask);
    ::sigaction(SIGBUS, &dfl, nullptr);
    ::raise(SIGBUS);
  }
}

// Registers [data, data + size); returns the slot, or -1 when the table is full.
int guard(const char* data, std::size_t size, std::atomic<bool>* faulted) {
  {
    std::lock_guard lock(g_install_mutex);
    if (g_live++ == 0) {
      g_page_size = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
      struct sigaction ours {};
      ours.sa_sigaction = on_sigbus;
      ours.sa_flags = SA_SIGINFO | SA_ONSTACK;
      ::sigemptyset(&ours.sa_mask);
      ::sigaction(SIGBUS, &ours, &g_previous);
    }
  }
  for (std::size_t i = 0; i < g_slots.size(); ++i) {
    GuardSlot& s = g_slots[i];
    int expected = GuardSlot::kFree;
    if (!s.state.compare_exchange_strong(expected, GuardSlot::kClaimed)) continue;
    s.begin.store(reinterpret_cast<std::uintptr_t>(data), std::memory_order_relaxed);
    s.end.store(reinterpret_cast<std::uintptr_t>(data) + size, std::memory_order_relaxed);
    s.faulted.store(faulted, std::memory_order_relaxed);
    s.state.store(GuardSlot::kLive, std::memory_order_release);
    return static_cast<int>(i);
  }
  return -1;
}

void unguard(int slot) {
  if (slot >= 0) g_slots[static_cast<std::size_t>(slot)].state.store(GuardSlot::kFree, std::memory_order_release);
  std::lock_guard lock(g_install_mutex);
  if (--g_live == 0) {
    // Put the previous handler back only if ours is still the one installed: someone who
    // replaced it since keeps theirs.
    struct sigaction now {};
    ::sigaction(SIGBUS, nullptr, &now);
    if ((now.sa_flags & SA_SIGINFO) && now.sa_sigaction == on_sigbus) ::sigaction(SIGBUS, &g_previous, nullptr);
  }
}

}  // namespace

MappedFile::MappedFile(const std::filesystem::path& path) : path_(path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(located(path.string(), std::filesystem::exists(path, ec) ? "not a regular file"
                                                                             : "no such file"));
  }
  fd_ = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd_ < 0) fail(path, "cannot open");
  struct stat st {};
  if (::fstat(fd_, &st) != 0) {
    const int e = errno;
    ::close(fd_);
    errno = e;
    fail(path, "cannot stat");
  }
  size_ = static_cast<std::size_t>(st.st_size);
  mtime_ = st.st_mtim;
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd_, 0);
    if (p == MAP_FAILED) {
      const int e = errno;
      ::close(fd_);
      errno = e;
      fail(path, "cannot map");
    }
    data_ = static_cast<const char*>(p);
    // Read ahead aggressively, and let the kernel drop what is behind.
    ::madvise(p, size_, MADV_SEQUENTIAL);
    guard_slot_ = guard(data_, size_, &faulted_);
  }
}

MappedFile::~MappedFile() {
  if (data_) {
    unguard(guard_slot_);
    ::munmap(const_cast<char*>(data_), size_);
  }
  ::close(fd_);
}

void MappedFile::release(std::size_t begin, std::size_t end) {
  const auto page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  // Rounded down at both ends, so that consecutive calls tile the file; a page shared
  // with the neighbouring range is at worst faulted in again.
  const std::size_t from = std::min(begin, size_) / page * page;
  const std::size_t to = std::min(end, size_) / page * page;
  if (!data_ || to <= from) return;
  ::madvise(const_cast<char*>(data_) + from, to - from, MADV_DONTNEED);
}

void MappedFile::check_unchanged() const {
  struct stat st {};
  const bool stat_ok = ::fstat(fd_, &st) == 0;
  const auto now = stat_ok ? static_cast<std::size_t>(st.st_size) : size_;
  std::string how;
  if (now < size_) {
    how = "truncated from " + std::to_string(size_) + " to " + std::to_string(now) + " bytes";
  } else if (faulted_.load(std::memory_order_relaxed)) {
    how = "part of it vanished from under the map: truncated and written again?";
  } else if (now != size_) {
    how = "its size went from " + std::to_string(size_) + " to " + std::to_string(now) + " bytes";
  } else if (stat_ok && (st.st_mtim.tv_sec != mtime_.tv_sec || st.st_mtim.tv_nsec != mtime_.tv_nsec)) {
    how = "modified since it was opened";
  } else {
    return;
  }
  throw InputError(located(path_.string(), "changed while being read (" + how + "); read it again once it is complete"));
}

}  // namespace covernet::data::nuscenes
