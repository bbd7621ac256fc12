// Seeded mutation tests of the .npy and pickle readers, run in the normal suite (and
// under ASan/UBSan by `scripts/test --sanitize`): any mutation of a valid file either
// parses or fails with an InputError — never a crash, a hang, another exception type or
// an unbounded allocation. Regression inputs for what the mutations found are below.

#include <gtest/gtest.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/npy.hpp"
#include "covernet/io/pickle.hpp"

namespace covernet::io {
namespace {

namespace fs = std::filesystem;

std::string from_hex(const std::string& hex) {
  std::string bytes;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    bytes.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return bytes;
}

// One random edit: bit flips, an interesting byte, a truncation, a duplicated or
// deleted span, or inserted random bytes.
std::string mutate(std::string s, std::mt19937_64& rng) {
  auto pick = [&](std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng() % n); };
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits; ++e) {
    switch (rng() % 6) {
      case 0:
        if (!s.empty()) s[pick(s.size())] ^= static_cast<char>(1u << (rng() % 8));
        break;
      case 1: {
        static const unsigned char interesting[] = {0x00, 0xff, 0x7f, 0x80, '(', ']', 'e', 'a', '.', 'h', 'q', '9'};
        if (!s.empty()) s[pick(s.size())] = static_cast<char>(interesting[rng() % sizeof interesting]);
        break;
      }
      case 2: s.resize(pick(s.size() + 1)); break;
      case 3: {
        const std::size_t at = pick(s.size()), len = pick(std::min<std::size_t>(64, s.size() - at) + 1);
        s.insert(at, s.substr(at, len));
        break;
      }
      case 4: {
        const std::size_t at = pick(s.size()), len = pick(std::min<std::size_t>(64, s.size() - at) + 1);
        s.erase(at, len);
        break;
      }
      case 5: {
        const std::size_t at = pick(s.size() + 1);
        for (int k = 0; k < 1 + static_cast<int>(rng() % 8); ++k) s.insert(s.begin() + static_cast<std::ptrdiff_t>(at), static_cast<char>(rng()));
        break;
      }
    }
  }
  return s;
}

template <typename Parse>
void fuzz(const std::vector<std::string>& seeds, int iterations, std::uint64_t seed, Parse&& parse) {
  std::mt19937_64 rng(seed);
  int parsed = 0, rejected = 0;
  for (int i = 0; i < iterations; ++i) {
    const std::string input = mutate(seeds[static_cast<std::size_t>(i) % seeds.size()], rng);
    try {
      parse(input);
      ++parsed;
    } catch (const InputError&) {
      ++rejected;
    }
    // Anything else propagates and fails the test with the exception's message.
  }
  EXPECT_GT(rejected, 0);
  ::testing::Test::RecordProperty("parsed", parsed);
  ::testing::Test::RecordProperty("rejected", rejected);
}

TEST(ParserFuzz, PickleMutationsParseOrFailCleanly) {
  std::vector<std::string> seeds = {
      from_hex("80035d7100285d71015d710228473ff80000000000004b0265615d71034740080000000000004"
               "7c01100000000000086710461652e"),
      from_hex("80035d7100285d710128473ff0000000000000474000000000000000656801652e")};
  const fs::path published = covernet::testing::shared_data() / "trajsets/epsilon_8.pkl";
  if (fs::exists(published)) seeds.push_back(read_file(published));
  fuzz(seeds, 20000, 1, [](const std::string& bytes) { parse_pickle(bytes, "fuzz.pkl"); });
}

TEST(ParserFuzz, NpyMutationsParseOrFailCleanly) {
  const fs::path dir = covernet::testing::temp_dir("npy_fuzz");
  write_npy(dir / "a.npy", {3, 2, 2}, std::vector<float>(12, 1.5f));
  write_npy(dir / "b.npy", {2, 3}, std::vector<double>(6, -2.0));
  const std::vector<std::string> seeds = {read_file(dir / "a.npy"), read_file(dir / "b.npy")};
  fuzz(seeds, 20000, 2, [&](const std::string& bytes) { parse_npy_f32(bytes, "fuzz.npy"); });
  fs::remove_all(dir);
}

// Regressions: inputs that must be refused with a message, not a crash.
TEST(ParserFuzz, DeepNestingIsRefused) {
  // 100000 nested lists would overflow the stack when freed.
  std::string deep = from_hex("8003") + std::string(100000, ']') + std::string(99999, 'a') + ".";
  try {
    parse_pickle(deep, "deep.pkl");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("nested deeper than 32"), std::string::npos) << e.what();
  }
}

TEST(ParserFuzz, CyclesThroughTheMemoAreRefused) {
  // W=[Z], Z=[X], then X.append(Z) via memo references: X -> Z -> X.
  try {
    parse_pickle(from_hex("80035d5d71005d710161616801680061" "2e"), "cycle.pkl");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("already part of another"), std::string::npos) << e.what();
  }
  // A list appended to itself.
  EXPECT_THROW(parse_pickle(from_hex("80035d71006800612e"), "self.pkl"), InputError);
}

TEST(ParserFuzz, OpcodesMayNotConsumeBelowAMark) {
  // [L1, L2] MARK APPEND APPENDS: the APPEND reaches below the MARK (found by the
  // mutation test: it once built a vector from a reversed range).
  EXPECT_THROW(parse_pickle(from_hex("80035d5d2861652e"), "mark.pkl"), InputError);
  EXPECT_THROW(parse_pickle(from_hex("80035d287100652e"), "put.pkl"), InputError);  // BINPUT after MARK
}

TEST(ParserFuzz, NpyShapesThatOverflowAreRefused) {
  const fs::path dir = covernet::testing::temp_dir("npy_overflow");
  std::string header = "{'descr': '<f4', 'fortran_order': False, 'shape': (4294967296, 4294967296, 2), }";
  header.append(118 - 1 - header.size(), ' ');
  header.push_back('\n');
  std::ofstream(dir / "o.npy", std::ios::binary)
      << std::string("\x93NUMPY\x01\x00", 8) << std::string("\x76\x00", 2) << header << std::string(16, '\0');
  try {
    read_npy_f32(dir / "o.npy");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("too large"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace covernet::io
