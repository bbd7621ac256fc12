#include "covernet/train/checkpoint.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <array>
#include <cerrno>
#include <cstring>
#include <fstream>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::train {

namespace fs = std::filesystem;

namespace {

constexpr char kMagic[8] = {'C', 'V', 'N', 'T', 'C', 'K', 'P', 'T'};
constexpr std::uint32_t kVersion = 1;

std::array<std::uint32_t, 256> make_crc_table() {
  std::array<std::uint32_t, 256> table{};
  for (std::uint32_t i = 0; i < 256; ++i) {
    std::uint32_t c = i;
    for (int k = 0; k < 8; ++k) c = (c & 1u) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
    table[i] = c;
  }
  return table;
}

void put_u32(std::string& s, std::size_t at, std::uint32_t v) {
  for (int i = 0; i < 4; ++i) s[at + i] = static_cast<char>((v >> (8 * i)) & 0xFFu);
}
void put_u64(std::string& s, std::size_t at, std::uint64_t v) {
  for (int i = 0; i < 8; ++i) s[at + i] = static_cast<char>((v >> (8 * i)) & 0xFFu);
}
std::uint64_t get_le(const std::string& s, std::size_t at, int bytes) {
  std::uint64_t v = 0;
  for (int i = 0; i < bytes; ++i) v |= static_cast<std::uint64_t>(static_cast<unsigned char>(s[at + i])) << (8 * i);
  return v;
}

void sync_path(const fs::path& path, int flags) {
  const int fd = ::open(path.c_str(), flags);
  if (fd < 0) return;
  ::fsync(fd);
  ::close(fd);
}

std::string hex32(std::uint32_t v) {
  char buf[11];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  static const std::array<std::uint32_t, 256> table = make_crc_table();
  crc = ~crc;
  for (std::uint8_t b : bytes) crc = table[(crc ^ b) & 0xFFu] ^ (crc >> 8);
  return ~crc;
}

void write_checkpoint_file(const fs::path& path, const std::string& payload, bool keep_previous) {
  std::string header(kCheckpointHeaderBytes, '\0');
  std::memcpy(header.data(), kMagic, sizeof kMagic);
  put_u32(header, 8, kVersion);
  put_u32(header, 12, crc32(payload));
  put_u64(header, 16, payload.size());
  const fs::path tmp = fs::path(path).concat(".tmp");
  const fs::path parent = path.has_parent_path() ? path.parent_path() : fs::path(".");
  try {
    {
      std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
      if (!out) throw InputError(located(path.string(), std::string("cannot write: ") + std::strerror(errno)));
      out.write(header.data(), static_cast<std::streamsize>(header.size()));
      out.write(payload.data(), static_cast<std::streamsize>(payload.size()));
      out.flush();
      if (!out) throw InputError(located(path.string(), "write failed (disk full?); the previous file is kept"));
    }
    sync_path(tmp, O_RDONLY);
    std::error_code ec;
    if (keep_previous && fs::exists(path, ec)) {
      fs::path prev = path;
      prev += ".prev";
      fs::rename(path, prev);
    }
    fs::rename(tmp, path);
    sync_path(parent, O_RDONLY | O_DIRECTORY);
  } catch (const fs::filesystem_error& e) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw InputError(located(path.string(), std::string("cannot write checkpoint: ") + e.what()));
  } catch (...) {
    std::error_code ignored;
    fs::remove(tmp, ignored);
    throw;
  }
}

std::string read_checkpoint_file(const fs::path& path) {
  const std::string bytes = io::read_file(path);
  const std::string where = path.string();
  if (bytes.size() < kCheckpointHeaderBytes) {
    throw InputError(located(where, "truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
                                        std::to_string(kCheckpointHeaderBytes) + "-byte checkpoint header"));
  }
  if (std::memcmp(bytes.data(), kMagic, sizeof kMagic) != 0) {
    throw InputError(located(where, "not a covernet checkpoint (bytes 0..7 are not \"CVNTCKPT\")"));
  }
  const auto version = static_cast<std::uint32_t>(get_le(bytes, 8, 4));
  if (version != kVersion) {
    throw InputError(located(where, "checkpoint format version " + std::to_string(version) +
                                        " (byte 8); this build reads version " + std::to_string(kVersion)));
  }
  const auto expected_crc = static_cast<std::uint32_t>(get_le(bytes, 12, 4));
  const std::uint64_t size = get_le(bytes, 16, 8);
  const std::uint64_t have = bytes.size() - kCheckpointHeaderBytes;
  if (have != size) {
    throw InputError(located(where, (have < size ? "truncated: " : "trailing bytes: ") + std::string("payload has ") +
                                        std::to_string(have) + " bytes, the header (byte 16) says " +
                                        std::to_string(size)));
  }
  std::string payload = bytes.substr(kCheckpointHeaderBytes);
  const std::uint32_t crc = crc32(payload);
  if (crc != expected_crc) {
    throw InputError(located(where, "corrupt: payload CRC-32 " + hex32(crc) + " differs from the header's " +
                                        hex32(expected_crc) + " (byte 12)"));
  }
  return payload;
}

std::optional<FoundCheckpoint> find_checkpoint(const fs::path& path) {
  fs::path prev = path;
  prev += ".prev";
  FoundCheckpoint found;
  bool any = false;
  for (const fs::path& candidate : {path, prev}) {
    std::error_code ec;
    if (!fs::exists(candidate, ec)) continue;
    any = true;
    try {
      found.payload = read_checkpoint_file(candidate);
      found.path = candidate;
      return found;
    } catch (const InputError& e) {
      found.rejected.push_back(e.what());
    }
  }
  if (!any) return std::nullopt;
  std::string message = "no intact checkpoint:";
  for (const auto& r : found.rejected) message += " [" + r + "]";
  throw InputError(message);
}

RunDirLock::RunDirLock(const fs::path& run_dir) {
  const fs::path lock_path = run_dir / ".lock";
  fd_ = ::open(lock_path.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (fd_ < 0) {
    throw InputError(located(lock_path.string(), std::string("cannot open the run lock: ") + std::strerror(errno)));
  }
  if (::flock(fd_, LOCK_EX | LOCK_NB) != 0) {
    const int err = errno;
    char buf[32] = {};
    const ssize_t n = ::pread(fd_, buf, sizeof buf - 1, 0);
    ::close(fd_);
    fd_ = -1;
    std::string holder = n > 0 ? std::string(buf, static_cast<std::size_t>(n)) : std::string("?");
    while (!holder.empty() && (holder.back() == '\n' || holder.back() == ' ')) holder.pop_back();
    if (err == EWOULDBLOCK) {
      throw InputError(located(run_dir.string(), "another training run (pid " + holder +
                                                     ") is using this RUN_DIR; refusing to interleave with it"));
    }
    throw InputError(located(lock_path.string(), std::string("cannot lock: ") + std::strerror(err)));
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    [[maybe_unused]] const ssize_t w = ::pwrite(fd_, pid.data(), pid.size(), 0);
  }
}

RunDirLock::~RunDirLock() {
  if (fd_ >= 0) ::close(fd_);  // closing drops the flock
}

}  // namespace covernet::train
