#include "covernet/train/checkpoint.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <fstream>
#include <limits>

#include <zlib.h>

#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::train {

namespace fs = std::filesystem;

namespace {

static_assert(kCheckpointMagic.size() == 8);
constexpr std::uint32_t kVersion = 1;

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

// Deflated entries larger than this are refused (a zip bomb, not libtorch's code files,
// which are kilobytes).
constexpr std::uint64_t kMaxDeflatedEntryBytes = 256ull << 20;

// Raw deflate data (zip method 8) of `size` bytes inflated to exactly `expected` bytes.
bool inflate_raw(const char* data, std::uint64_t size, std::uint64_t expected, std::string& out) {
  if (size > std::numeric_limits<uInt>::max()) return false;
  out.assign(static_cast<std::size_t>(expected), '\0');
  z_stream zs{};
  if (inflateInit2(&zs, -MAX_WBITS) != Z_OK) return false;
  zs.next_in = reinterpret_cast<Bytef*>(const_cast<char*>(data));
  zs.avail_in = static_cast<uInt>(size);
  zs.next_out = reinterpret_cast<Bytef*>(out.data());
  zs.avail_out = static_cast<uInt>(expected);
  const int ret = inflate(&zs, Z_FINISH);
  const bool ok = ret == Z_STREAM_END && zs.total_out == expected;
  inflateEnd(&zs);
  return ok;
}

std::string hex32(std::uint32_t v) {
  char buf[11];
  std::snprintf(buf, sizeof buf, "0x%08x", v);
  return buf;
}

}  // namespace

std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc) {
  // zlib's (several bytes per step, ~5x the byte table), in chunks its uInt length holds.
  uLong c = crc;
  for (std::size_t at = 0; at < bytes.size();) {
    const std::size_t n = std::min<std::size_t>(bytes.size() - at, 1u << 30);
    c = ::crc32(c, bytes.data() + at, static_cast<uInt>(n));
    at += n;
  }
  return static_cast<std::uint32_t>(c);
}

void write_checkpoint_file(const fs::path& path, const std::string& payload, const CheckpointWriteOptions& options) {
  const bool keep_previous = options.keep_previous;
  std::string header(kCheckpointHeaderBytes, '\0');
  std::memcpy(header.data(), kCheckpointMagic.data(), kCheckpointMagic.size());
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

std::string zip_archive_problem(const std::string& bytes) {
  // Zip (APPNOTE 6.3): end of central directory record (EOCD, "PK\5\6", 22 bytes + a
  // comment of up to 65535), with the zip64 EOCD locator ("PK\6\7", 20 bytes) before it
  // when counts or offsets do not fit 16 / 32 bits.
  const std::uint64_t n = bytes.size();
  auto u = [&](std::uint64_t at, int width) { return get_le(bytes, static_cast<std::size_t>(at), width); };
  auto fits = [&](std::uint64_t at, std::uint64_t len) { return at <= n && len <= n - at; };
  if (n < 22) return "archive of " + std::to_string(n) + " bytes is shorter than a zip end record";
  std::uint64_t eocd = n;
  for (std::uint64_t at = n - 22;; --at) {
    if (u(at, 4) == 0x06054b50u) {
      eocd = at;
      break;
    }
    if (at == 0 || n - 22 - at >= 65535) break;
  }
  if (eocd == n) return "no zip end-of-central-directory record";
  std::uint64_t entries = u(eocd + 10, 2), cd_size = u(eocd + 12, 4), cd_offset = u(eocd + 16, 4);
  if (entries == 0xFFFF || cd_size == 0xFFFFFFFFu || cd_offset == 0xFFFFFFFFu) {
    if (eocd < 20 || u(eocd - 20, 4) != 0x07064b50u) return "zip64 fields without a zip64 end record locator";
    const std::uint64_t z = u(eocd - 20 + 8, 8);
    if (!fits(z, 56) || u(z, 4) != 0x06064b50u) return "zip64 end record locator points to no zip64 end record";
    entries = u(z + 32, 8);
    cd_size = u(z + 40, 8);
    cd_offset = u(z + 48, 8);
  }
  if (!fits(cd_offset, cd_size)) return "central directory (byte " + std::to_string(cd_offset) + ") beyond the archive";
  if (entries > cd_size / 46) return "central directory of " + std::to_string(cd_size) + " bytes cannot hold " +
                                     std::to_string(entries) + " entries";
  std::uint64_t p = cd_offset;
  const std::uint64_t cd_end = cd_offset + cd_size;
  for (std::uint64_t i = 0; i < entries; ++i) {
    const std::string at = "zip entry " + std::to_string(i) + " (central directory byte " + std::to_string(p) + ")";
    if (p + 46 > cd_end || u(p, 4) != 0x02014b50u) return at + ": not a central directory header";
    const std::uint64_t method = u(p + 10, 2), crc = u(p + 16, 4);
    std::uint64_t csize = u(p + 20, 4), usize = u(p + 24, 4), local = u(p + 42, 4);
    const std::uint64_t name_len = u(p + 28, 2), extra_len = u(p + 30, 2), comment_len = u(p + 32, 2);
    if (p + 46 + name_len + extra_len + comment_len > cd_end) return at + ": name or extra field beyond the directory";
    const std::string name = bytes.substr(static_cast<std::size_t>(p + 46), static_cast<std::size_t>(name_len));
    const std::string entry = "zip entry '" + name + "'";
    // Zip64 extended information (id 1): the 8-byte values of the fields saturated above,
    // in the order usize, csize, local header offset.
    for (std::uint64_t e = p + 46 + name_len, end = e + extra_len; e + 4 <= end;) {
      const std::uint64_t id = u(e, 2), len = u(e + 2, 2);
      if (e + 4 + len > end) return entry + ": extra field beyond its header";
      if (id == 1) {
        std::uint64_t f = e + 4;
        for (std::uint64_t* field : {&usize, &csize, &local}) {
          if (*field != 0xFFFFFFFFu) continue;
          if (f + 8 > e + 4 + len) return entry + ": zip64 extra field too short";
          *field = u(f, 8);
          f += 8;
        }
      }
      e += 4 + len;
    }
    // libtorch stores tensors and pickles (method 0) and deflates its code files (8).
    if (method != 0 && method != 8) return entry + ": compression method " + std::to_string(method) + " (not 0 or 8)";
    if (method == 0 && csize != usize) {
      return entry + ": stored sizes differ (" + std::to_string(csize) + ", " + std::to_string(usize) + ")";
    }
    if (method == 8 && usize > kMaxDeflatedEntryBytes) {
      return entry + ": deflated to " + std::to_string(usize) + " bytes, more than a checkpoint's code files";
    }
    if (!fits(local, 30) || u(local, 4) != 0x04034b50u) {
      return entry + ": no local header at byte " + std::to_string(local);
    }
    const std::uint64_t data = local + 30 + u(local + 26, 2) + u(local + 28, 2);
    if (!fits(data, csize)) return entry + ": " + std::to_string(csize) + " bytes of data beyond the archive";
    std::string inflated;
    const char* content = bytes.data() + data;
    std::uint64_t content_size = csize;
    if (method == 8) {
      if (!inflate_raw(content, csize, usize, inflated)) return entry + ": deflate data damaged";
      content = inflated.data();
      content_size = usize;
    }
    const std::uint32_t actual = crc32({reinterpret_cast<const std::uint8_t*>(content),
                                        static_cast<std::size_t>(content_size)});
    if (actual != crc) {
      return entry + ": data CRC-32 " + hex32(actual) + " differs from the directory's " +
             hex32(static_cast<std::uint32_t>(crc));
    }
    p += 46 + name_len + extra_len + comment_len;
  }
  return "";
}

std::string read_checkpoint_file(const fs::path& path) {
  const std::string bytes = io::read_file(path);
  const std::string where = path.string();
  if (bytes.size() < kCheckpointHeaderBytes) {
    throw InputError(located(where, "truncated: " + std::to_string(bytes.size()) + " bytes, shorter than the " +
                                        std::to_string(kCheckpointHeaderBytes) + "-byte checkpoint header"));
  }
  if (std::memcmp(bytes.data(), kCheckpointMagic.data(), kCheckpointMagic.size()) != 0) {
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
