#pragma once
// Checkpoint files and the RUN_DIR lock.
//
// A checkpoint file is a 32-byte header followed by a libtorch archive (the zip format
// torch::serialize::OutputArchive writes; `tail -c +33 best.pt > plain.pt` gives a file
// libtorch reads as is):
//   bytes 0..7    magic "CVNTCKPT"
//   bytes 8..11   format version, uint32 little-endian (1)
//   bytes 12..15  CRC-32 (IEEE 802.3, zlib's) of the payload, uint32 little-endian
//   bytes 16..23  payload size in bytes, uint64 little-endian
//   bytes 24..31  zero
// A file whose size, magic, version or CRC disagree is corrupt: read_checkpoint_file says
// which and where. Writing goes to a temporary beside the target, fsync, then rename; the
// file it replaces is kept as <name>.prev (last.pt -> last.pt.prev), so that a checkpoint
// damaged later (disk, truncation) still leaves the one before it.

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace covernet::train {

// CRC-32 (polynomial 0xEDB88320, zlib's crc32): crc32("123456789") == 0xCBF43926.
std::uint32_t crc32(std::span<const std::uint8_t> bytes, std::uint32_t crc = 0);
inline std::uint32_t crc32(const std::string& bytes) {
  return crc32({reinterpret_cast<const std::uint8_t*>(bytes.data()), bytes.size()});
}

inline constexpr std::size_t kCheckpointHeaderBytes = 32;
inline constexpr std::string_view kCheckpointMagic = "CVNTCKPT";

// What names a checkpoint's payload without reading it: the CRC-32 and size its header
// records (bytes 12..23, raw); "" when the file is missing, shorter than that or without
// the magic. Inline and torch-free: the experiment hashes a fine-tune's source with it,
// in builds without libtorch too.
inline std::string checkpoint_fingerprint(const std::filesystem::path& path) {
  std::ifstream in(path, std::ios::binary);
  char header[24];
  if (!in.read(header, sizeof header) || std::string_view(header, 8) != kCheckpointMagic) return "";
  return std::string(header + 12, 12);
}

struct CheckpointWriteOptions {
  bool keep_previous = false;  // rename an existing `path` to `path`.prev first (last.pt's fallback)
};

// Writes header + payload atomically to `path`. Throws InputError naming the file on
// failure (a full disk leaves `path` as it was).
void write_checkpoint_file(const std::filesystem::path& path, const std::string& payload,
                           const CheckpointWriteOptions& options = {});

// The payload of a checkpoint file after checking its header and CRC. Throws InputError
// naming the file and what is wrong (missing, truncated at byte N of M, bad magic, CRC
// mismatch).
std::string read_checkpoint_file(const std::filesystem::path& path);

// What is wrong with the zip archive `bytes` (libtorch's archive format), "" when nothing:
// every central-directory entry must have a local header, be stored uncompressed (as
// libtorch writes them) and match the CRC-32 the directory records. Why: libtorch 1.13
// builds miniz with its CRC checks off, and its unpickler is not hardened against damage
// (the checkpoint fuzz test found a stack overflow in its type parser), so a payload is
// checked here before libtorch reads it. A file forged with consistent CRCs still reaches
// libtorch: checkpoints, like torch.load's files, are for trusted sources.
std::string zip_archive_problem(const std::string& bytes);

// The newest intact checkpoint among `path` and `path`.prev.
struct FoundCheckpoint {
  std::filesystem::path path;
  std::string payload;
  std::vector<std::string> rejected;  // why newer files were passed over
};
// nullopt when neither file exists; throws InputError (listing both problems) when files
// exist but none is intact.
std::optional<FoundCheckpoint> find_checkpoint(const std::filesystem::path& path);

// An exclusive flock on RUN_DIR/.lock for as long as the object lives (the kernel drops it
// when the process dies, SIGKILL included). A second holder is refused with an InputError
// naming the folder and the pid that holds it.
class RunDirLock {
 public:
  explicit RunDirLock(const std::filesystem::path& run_dir);
  ~RunDirLock();
  RunDirLock(const RunDirLock&) = delete;
  RunDirLock& operator=(const RunDirLock&) = delete;

 private:
  int fd_ = -1;
};

}  // namespace covernet::train
