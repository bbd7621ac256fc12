#include "covernet/io/mapped_npy.hpp"

#include <fcntl.h>
#include <sys/mman.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <stdexcept>

#include "covernet/core/error.hpp"
#include "covernet/io/npy.hpp"

namespace covernet::io {

namespace fs = std::filesystem;

namespace {

std::string error_text(const char* what, int err) { return std::string(what) + ": " + std::strerror(err); }

}  // namespace

MappedNpyWriter::MappedNpyWriter(fs::path path, std::string_view descr, std::size_t item_bytes,
                                 std::vector<std::size_t> shape)
    : path_(std::move(path)), shape_(std::move(shape)) {
  if (shape_.empty()) throw std::invalid_argument("MappedNpyWriter: a 0-d array has no slices");
  slice_bytes_ = item_bytes;
  for (std::size_t i = 1; i < shape_.size(); ++i) {
    if (__builtin_mul_overflow(slice_bytes_, shape_[i], &slice_bytes_)) {
      throw InputError(located(path_.string(), "shape " + shape_string(shape_) + " is too large"));
    }
  }
  const std::string preamble = npy_preamble(descr, shape_);
  header_bytes_ = preamble.size();
  std::size_t data_bytes = 0;
  if (__builtin_mul_overflow(slice_bytes_, shape_[0], &data_bytes) ||
      __builtin_add_overflow(data_bytes, header_bytes_, &file_bytes_)) {
    throw InputError(located(path_.string(), "shape " + shape_string(shape_) + " is too large"));
  }
  const fs::path parent = path_.has_parent_path() ? path_.parent_path() : fs::path(".");
  if (!fs::is_directory(parent)) {
    throw InputError(located(path_.string(), "cannot write: folder " + parent.string() + " does not exist"));
  }
  tmp_ = path_;
  tmp_ += ".tmp." + std::to_string(::getpid());
  fd_ = ::open(tmp_.c_str(), O_RDWR | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd_ < 0) throw InputError(located(path_.string(), error_text("cannot write", errno)));
  // posix_fallocate returns the error rather than setting errno.
  if (const int err = ::posix_fallocate(fd_, 0, static_cast<off_t>(file_bytes_)); err != 0) {
    discard();
    throw InputError(located(path_.string(), error_text(("cannot reserve " + std::to_string(file_bytes_) +
                                                         " bytes").c_str(), err)));
  }
  void* map = ::mmap(nullptr, file_bytes_, PROT_READ | PROT_WRITE, MAP_SHARED, fd_, 0);
  if (map == MAP_FAILED) {
    const int err = errno;
    discard();
    throw InputError(located(path_.string(), error_text("cannot map", err)));
  }
  map_ = static_cast<std::uint8_t*>(map);
  std::memcpy(map_, preamble.data(), preamble.size());
}

MappedNpyWriter::~MappedNpyWriter() { discard(); }

std::span<std::uint8_t> MappedNpyWriter::slice(std::size_t i) {
  if (map_ == nullptr) throw std::logic_error("MappedNpyWriter::slice after commit");
  if (i >= shape_[0]) {
    throw std::out_of_range("MappedNpyWriter::slice " + std::to_string(i) + " of " + std::to_string(shape_[0]));
  }
  return {map_ + header_bytes_ + i * slice_bytes_, slice_bytes_};
}

std::span<std::uint8_t> MappedNpyWriter::prepared_slice(std::size_t i) {
  const std::span<std::uint8_t> s = slice(i);
#ifdef MADV_POPULATE_WRITE
  // madvise wants a page-aligned start: from the page holding the slice's first byte.
  const auto page = static_cast<std::uintptr_t>(::sysconf(_SC_PAGESIZE));
  const auto first = reinterpret_cast<std::uintptr_t>(s.data()) & ~(page - 1);
  const std::size_t length = reinterpret_cast<std::uintptr_t>(s.data()) + s.size() - first;
  ::madvise(reinterpret_cast<void*>(first), length, MADV_POPULATE_WRITE);  // advice only: failure is harmless
#endif
  return s;
}

void MappedNpyWriter::write_slice(std::size_t i, std::span<const std::uint8_t> bytes) {
  const std::span<std::uint8_t> target = slice(i);  // the checks: not committed, i in range
  if (bytes.size() != target.size()) {
    throw std::invalid_argument("MappedNpyWriter::write_slice: " + std::to_string(bytes.size()) +
                                " bytes for a slice of " + std::to_string(target.size()));
  }
  auto offset = static_cast<off_t>(header_bytes_ + i * slice_bytes_);
  for (std::size_t done = 0; done < bytes.size();) {
    const ssize_t n = ::pwrite(fd_, bytes.data() + done, bytes.size() - done, offset);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) throw InputError(located(path_.string(), error_text("write failed", n < 0 ? errno : EIO)));
    done += static_cast<std::size_t>(n);
    offset += n;
  }
}

void MappedNpyWriter::commit(bool sync) {
  if (fd_ < 0) throw std::logic_error("MappedNpyWriter::commit twice");
  std::string problem;
  if (::munmap(map_, file_bytes_) != 0) problem = error_text("munmap failed", errno);
  map_ = nullptr;
  if (problem.empty() && sync && ::fsync(fd_) != 0) problem = error_text("fsync failed", errno);
  if (::close(fd_) != 0 && problem.empty()) problem = error_text("close failed", errno);
  fd_ = -1;
  if (problem.empty() && ::rename(tmp_.c_str(), path_.c_str()) != 0) problem = error_text("rename failed", errno);
  if (!problem.empty()) {
    ::unlink(tmp_.c_str());
    throw InputError(located(path_.string(), problem));
  }
  tmp_.clear();
}

void MappedNpyWriter::discard() noexcept {
  if (map_ != nullptr) ::munmap(map_, file_bytes_);
  map_ = nullptr;
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  if (!tmp_.empty()) ::unlink(tmp_.c_str());
  tmp_.clear();
}

}  // namespace covernet::io
