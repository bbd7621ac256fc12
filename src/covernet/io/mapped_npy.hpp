#pragma once
// A .npy file written in place through a memory map, for arrays too large to build in
// memory first (a split's rasters: 838 x 500 x 500 x 3 bytes = 629 MB for mini_train).
// The file is sized up front (posix_fallocate, so a full disk fails here rather than as
// SIGBUS on a mapped page), threads fill their own slices, and commit() renames it into
// place; until then it lives under a temporary name beside the target, removed when the
// writer is destroyed uncommitted. numpy reads the result with np.load(mmap_mode="r").

#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace covernet::io {

class MappedNpyWriter {
 public:
  // `descr` is numpy's dtype string ('|u1', '<f4', ...) of items of `item_bytes` bytes;
  // `shape` in C order, outermost first. InputError naming `path` when the folder is
  // missing, the disk has no room or the file cannot be mapped.
  MappedNpyWriter(std::filesystem::path path, std::string_view descr, std::size_t item_bytes,
                  std::vector<std::size_t> shape);
  ~MappedNpyWriter();
  MappedNpyWriter(const MappedNpyWriter&) = delete;
  MappedNpyWriter& operator=(const MappedNpyWriter&) = delete;

  // The i-th slice along the first axis (prod(shape[1:]) items); threads may fill
  // different slices at once. std::out_of_range past shape[0].
  std::span<std::uint8_t> slice(std::size_t i);
  // The same, its pages made present and writable first (MADV_POPULATE_WRITE), so that
  // the cost of allocating them is paid here, in one call, rather than as ~180 page
  // faults inside whatever fills the slice. Where the kernel lacks it (before Linux
  // 5.14) the pages fault in as they are written; the contents are the same.
  std::span<std::uint8_t> prepared_slice(std::size_t i);
  // Copies `bytes` (exactly one slice) into slice i through the file (pwrite) rather than
  // the map: the kernel then copies into fresh page-cache pages without first zeroing
  // them and without a fault per page. For a slice built elsewhere this is the cheaper
  // way in (a 750 kB raster: ~0.17-0.25 ms against ~0.34-0.39 ms for prepared_slice +
  // memcpy, and the memcpy's cache misses slowed the next render too; docs/raster.md).
  // Threads may write different slices at once. std::invalid_argument for a wrong size,
  // InputError naming the file when the write fails.
  void write_slice(std::size_t i, std::span<const std::uint8_t> bytes);
  // Unmaps, flushes to disk when `sync` (fsync), and renames over the target. The writer
  // is spent afterwards. InputError naming the target on failure.
  void commit(bool sync = true);

  std::size_t header_bytes() const { return header_bytes_; }
  std::size_t file_bytes() const { return file_bytes_; }

 private:
  void discard() noexcept;

  std::filesystem::path path_, tmp_;
  std::vector<std::size_t> shape_;
  std::size_t slice_bytes_ = 0, header_bytes_ = 0, file_bytes_ = 0;
  int fd_ = -1;
  std::uint8_t* map_ = nullptr;
};

}  // namespace covernet::io
