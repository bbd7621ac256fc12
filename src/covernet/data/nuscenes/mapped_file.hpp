#pragma once
// A whole file mapped read-only, for the table scanner. Reading trainval's ~500 MB
// sample_annotation.json into a buffer cost a kernel copy, a page fault per fresh page and
// a resident buffer the size of the file; a map costs none of them, and the pages already
// scanned can be handed back (release_before), so the scan holds only a few MB of the file
// at a time however large it is.

#include <cstddef>
#include <filesystem>
#include <string_view>

namespace covernet::data::nuscenes {

class MappedFile {
 public:
  // Throws InputError naming `path` if it is missing, not a regular file or cannot be
  // mapped. An empty file maps to no bytes.
  explicit MappedFile(const std::filesystem::path& path);
  ~MappedFile();
  MappedFile(const MappedFile&) = delete;
  MappedFile& operator=(const MappedFile&) = delete;

  std::string_view bytes() const { return {data_, size_}; }

  // Drops the whole pages before `offset` from this process's resident set. They stay in
  // the page cache, and reading them again faults them back in, so this is only a hint.
  // (Mapping the next window ahead with MADV_POPULATE_READ was tried: no faster here, and
  // 29 MB more resident at 20x mini.)
  void release_before(std::size_t offset);

 private:
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  std::size_t released_ = 0;  // bytes [0, released_) already handed back
};

}  // namespace covernet::data::nuscenes
