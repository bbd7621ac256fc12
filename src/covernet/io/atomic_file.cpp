#include "covernet/io/atomic_file.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>

#include "covernet/core/error.hpp"

namespace covernet::io {

namespace fs = std::filesystem;

namespace {

fs::path temporary_beside(const fs::path& path) {
  fs::path tmp = path;
  tmp += ".tmp." + std::to_string(::getpid());
  return tmp;
}

// Makes the temporary's bytes durable before the rename makes them visible.
void sync_file(const fs::path& path) {
  const int fd = ::open(path.c_str(), O_RDONLY);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

}  // namespace

void write_file_atomic(const fs::path& path, const std::function<void(std::ostream&)>& write) {
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  if (!fs::is_directory(parent)) {
    throw InputError(located(path.string(), "cannot write: folder " + parent.string() +
                                                " does not exist"));
  }
  const fs::path tmp = temporary_beside(path);
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) {
        throw InputError(located(path.string(), std::string("cannot write: ") +
                                                    std::strerror(errno)));
      }
      write(out);
      out.flush();
      if (!out) throw InputError(located(path.string(), "write failed (disk full?)"));
    }
    sync_file(tmp);
    fs::rename(tmp, path);
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

void write_text_atomic(const fs::path& path, const std::string& text) {
  write_file_atomic(path, [&](std::ostream& out) { out.write(text.data(), text.size()); });
}

std::string read_file(const fs::path& path) {
  std::error_code ec;
  if (!fs::is_regular_file(path, ec)) {
    throw InputError(located(path.string(), fs::exists(path, ec) ? "not a regular file"
                                                                 : "no such file"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(located(path.string(), std::string("cannot open: ") +
                                                       std::strerror(errno)));
  std::ostringstream buffer;
  buffer << in.rdbuf();
  if (in.bad()) throw InputError(located(path.string(), "read failed"));
  return std::move(buffer).str();
}

}  // namespace covernet::io
