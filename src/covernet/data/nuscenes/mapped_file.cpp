#include "covernet/data/nuscenes/mapped_file.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <string>

#include "covernet/core/error.hpp"

namespace covernet::data::nuscenes {

namespace {
[[noreturn]] void fail(const std::filesystem::path& path, const std::string& what) {
  throw InputError(located(path.string(), what + ": " + std::strerror(errno)));
}
}  // namespace

MappedFile::MappedFile(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) {
    throw InputError(located(path.string(), std::filesystem::exists(path, ec) ? "not a regular file"
                                                                             : "no such file"));
  }
  const int fd = ::open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) fail(path, "cannot open");
  struct stat st {};
  if (::fstat(fd, &st) != 0) {
    const int e = errno;
    ::close(fd);
    errno = e;
    fail(path, "cannot stat");
  }
  size_ = static_cast<std::size_t>(st.st_size);
  if (size_ > 0) {
    void* p = ::mmap(nullptr, size_, PROT_READ, MAP_PRIVATE, fd, 0);
    if (p == MAP_FAILED) {
      const int e = errno;
      ::close(fd);
      errno = e;
      fail(path, "cannot map");
    }
    data_ = static_cast<const char*>(p);
    // Read ahead aggressively, and let the kernel drop what is behind.
    ::madvise(p, size_, MADV_SEQUENTIAL);
  }
  ::close(fd);  // the map keeps the file open
}

MappedFile::~MappedFile() {
  if (data_) ::munmap(const_cast<char*>(data_), size_);
}

void MappedFile::release_before(std::size_t offset) {
  const auto page = static_cast<std::size_t>(::sysconf(_SC_PAGESIZE));
  const std::size_t end = std::min(offset, size_) / page * page;
  if (!data_ || end <= released_) return;
  ::madvise(const_cast<char*>(data_) + released_, end - released_, MADV_DONTNEED);
  released_ = end;
}

}  // namespace covernet::data::nuscenes
