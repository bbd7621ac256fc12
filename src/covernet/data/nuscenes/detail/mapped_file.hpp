#pragma once
// A whole file mapped read-only, for the table scanner. Reading trainval's ~500 MB
// sample_annotation.json into a buffer cost a kernel copy, a page fault per fresh page and
// a resident buffer the size of the file; a map costs none of them, and the pages already
// scanned can be handed back (release), so the scan holds only a few MB of the file at a
// time however large it is.
//
// A mapped file that shrinks under the reader (another process truncating or rewriting
// it) makes every read past its new end a SIGBUS, which would kill the process. While a
// MappedFile lives, a SIGBUS at one of its addresses instead maps a page of zeros there
// and marks the file as changed (the read goes on and sees NULs, which no JSON holds
// outside a string and none inside one, so the scan fails soon after); check_unchanged()
// then turns whatever followed into an InputError saying so. A zero page, not a
// siglongjmp out of the scanner, because the scanner's frames hold strings and vectors
// whose destructors a longjmp would skip (undefined behaviour in C++), and a read
// resumed on zeros needs no change to the scanner at all.

#include <atomic>
#include <cstddef>
#include <ctime>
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

  // Drops the pages from the one holding `begin` to the one before `end`'s from this process's resident set. They stay
  // in the page cache, and reading them again faults them back in, so this is only a hint.
  // Threads scanning disjoint parts of the file may each release their own part.
  // (Mapping the next window ahead with MADV_POPULATE_READ was tried: no faster here, and
  // 29 MB more resident at 20x mini.)
  void release(std::size_t begin, std::size_t end);

  // Throws InputError "<file>: changed while being read (...)" if a read of the mapping
  // faulted (the file shrank under it) or the file's size or modification time now
  // differs from when it was mapped; returns otherwise. Call it after a scan, and before
  // reporting a scan's error: a file cut short mid-page reads as zeros without a fault,
  // and its syntax error would otherwise be reported as the file's own.
  void check_unchanged() const;

 private:
  std::filesystem::path path_;
  const char* data_ = nullptr;
  std::size_t size_ = 0;
  int fd_ = -1;  // kept open for check_unchanged's fstat
  std::timespec mtime_{};
  int guard_slot_ = -1;  // this mapping's place in the SIGBUS handler's table; -1: none
  std::atomic<bool> faulted_{false};  // set by the SIGBUS handler
};

}  // namespace covernet::data::nuscenes
