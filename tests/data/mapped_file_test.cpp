#include "covernet/data/nuscenes/detail/mapped_file.hpp"

#include <gtest/gtest.h>

#include <signal.h>
#include <unistd.h>

#include <string>

#include "../support/input_error.hpp"
#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/nuscenes/detail/json_records.hpp"
#include "covernet/io/atomic_file.hpp"

namespace covernet::data::nuscenes {
namespace {

namespace fs = std::filesystem;

// ~3 MB of records, so that a truncation leaves most of the mapping beyond the file's
// end (where a read is a SIGBUS, not zeros).
std::string many_records(std::size_t n) {
  std::string bytes = "[\n";
  for (std::size_t i = 0; i < n; ++i) {
    bytes += std::string(i ? ",\n" : "") + "{\"i\": " + std::to_string(i) + ", \"pad\": \"" + std::string(300, 'p') + "\"}";
  }
  return bytes + "\n]\n";
}

std::string error_of(const std::function<void()>& f) {
  return testing::input_error_of([&] { f(); }, "(no error)");
}

void* sigbus_handler_now() {
  struct sigaction now {};
  ::sigaction(SIGBUS, nullptr, &now);
  return (now.sa_flags & SA_SIGINFO) ? reinterpret_cast<void*>(now.sa_sigaction)
                                     : reinterpret_cast<void*>(now.sa_handler);
}

// The pages past the new end read as zeros instead of killing the process, and the
// file is reported as changed. The handler is the process's own again afterwards.
TEST(MappedFile, AFileTruncatedUnderTheMapIsAnInputErrorNotASigbus) {
  const fs::path dir = covernet::testing::temp_dir("mapped_file");
  const fs::path path = dir / "t.json";
  io::write_file_atomic(path, [](std::ostream& o) { o << std::string(3 * 4096 + 10, 'x'); });
  void* const before = sigbus_handler_now();
  {
    MappedFile file(path);
    EXPECT_NE(sigbus_handler_now(), before);
    file.check_unchanged();  // untouched: no error
    ASSERT_EQ(::truncate(path.c_str(), 0), 0);
    const volatile char* bytes = file.bytes().data();
    EXPECT_EQ(bytes[2 * 4096 + 5], '\0');  // would have been a SIGBUS
    EXPECT_EQ(bytes[0], '\0');
    EXPECT_EQ(error_of([&] { file.check_unchanged(); }),
              path.string() + ": changed while being read (truncated from 12298 to 0 bytes); read it again once it "
                              "is complete");
  }
  EXPECT_EQ(sigbus_handler_now(), before);
}

// Truncated from inside the scan (by on_record, between two records), to nothing and to
// the middle of a page (whose tail then reads as zeros without a fault): either way the
// error says the file changed, not that it is malformed JSON.
TEST(MappedFile, ATableTruncatedWhileBeingScannedIsReportedAsChanged) {
  const fs::path dir = covernet::testing::temp_dir("mapped_file_scan");
  const fs::path path = dir / "t.json";
  const std::string bytes = many_records(10000);
  for (const off_t to : {off_t{0}, off_t{5000}, static_cast<off_t>(bytes.size() / 2 + 123)}) {
    for (const bool halves : {false, true}) {
      io::write_file_atomic(path, [&](std::ostream& o) { o << bytes; });
      const auto cut = [&](std::size_t index) {
        if (index == 3) {
          ASSERT_EQ(::truncate(path.c_str(), to), 0);
        }
      };
      const std::string error = error_of([&] {
        if (halves) {
          read_json_records_in_halves(
              path, "thing", 1, [&](int half, const FlatRecord& r) { if (half == 0) cut(r.index()); }, [] {});
        } else {
          read_json_records(path, "thing", [&](const FlatRecord& r) { cut(r.index()); });
        }
      });
      EXPECT_EQ(error, path.string() + ": changed while being read (truncated from " + std::to_string(bytes.size()) +
                           " to " + std::to_string(to) + " bytes); read it again once it is complete")
          << "truncated to " << to << (halves ? ", two threads" : "");
    }
  }
}

// A file truncated after it was mapped and before the scan: the first read faults.
TEST(MappedFile, ATableTruncatedBeforeTheScanIsReportedAsChanged) {
  const fs::path dir = covernet::testing::temp_dir("mapped_file_before");
  const fs::path path = dir / "t.json";
  io::write_file_atomic(path, [](std::ostream& o) { o << many_records(100); });
  MappedFile file(path);
  ASSERT_EQ(::truncate(path.c_str(), 0), 0);
  EXPECT_NE(error_of([&] {
              try {
                parse_json_records(file.bytes(), path, "thing", [](const FlatRecord&) {});
              } catch (...) {
                file.check_unchanged();
                throw;
              }
            }).find("t.json: changed while being read (truncated from "),
            std::string::npos);
}

}  // namespace
}  // namespace covernet::data::nuscenes
