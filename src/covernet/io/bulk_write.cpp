#include "covernet/io/bulk_write.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <string>

#include "covernet/core/error.hpp"

namespace covernet::io {

namespace fs = std::filesystem;

namespace {

std::string error_text(const char* what) { return std::string(what) + ": " + std::strerror(errno); }

}  // namespace

void write_file_renamed(const fs::path& path, std::span<const std::uint8_t> bytes) {
  fs::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) throw InputError(located(path.string(), error_text("cannot write")));
  std::string problem;
  for (std::size_t done = 0; done < bytes.size() && problem.empty();) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) problem = error_text("write failed");
    else done += static_cast<std::size_t>(n);
  }
  if (::close(fd) != 0 && problem.empty()) problem = error_text("close failed");
  if (problem.empty() && ::rename(tmp.c_str(), path.c_str()) != 0) problem = error_text("rename failed");
  if (!problem.empty()) {
    ::unlink(tmp.c_str());
    throw InputError(located(path.string(), problem));
  }
}

void sync_filesystem(const fs::path& folder) {
  const int fd = ::open(folder.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw InputError(located(folder.string(), error_text("cannot open to sync")));
  const int rc = ::syncfs(fd);
  const std::string problem = rc != 0 ? error_text("syncfs failed") : "";
  ::close(fd);
  if (!problem.empty()) throw InputError(located(folder.string(), problem));
}

}  // namespace covernet::io
