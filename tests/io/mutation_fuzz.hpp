#pragma once
// Seeded mutation fuzzing inside the normal test suite (and under ASan/UBSan by
// `scripts/test --sanitize-parsers`). A parser is given mutations of small valid seed
// files; every input must either parse or throw covernet::InputError whose message
// names the file and says where (record, field, byte offset...). Anything else — a
// crash, another exception type, an input that takes seconds — fails the test, and the
// input is saved (its path and leading bytes are printed) so that it can become a
// regression case.
//
// Mutations: bit flips, interesting bytes, truncation, deletion, duplication and
// insertion of chunks; for text formats also numbers replaced by extreme values
// (1e308, 1e400, -1, NaN, 2^64, ...), strings replaced by hostile ones ("../x", "a/b",
// 10 000 bytes, a lone surrogate), JSON tokens inserted and deep nesting inserted.
//
// COVERNET_FUZZ_SCALE (a number, default 1) scales the number of iterations.

#include <gtest/gtest.h>

#include <chrono>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <random>
#include <string>
#include <vector>

#include "covernet/core/error.hpp"

namespace covernet::testing::fuzz {

inline int scaled(int iterations) {
  const char* env = std::getenv("COVERNET_FUZZ_SCALE");
  if (!env) return iterations;
  const double scale = std::atof(env);
  return scale > 0 ? std::max(1, static_cast<int>(iterations * scale)) : iterations;
}

inline std::size_t pick(std::mt19937_64& rng, std::size_t n) { return n == 0 ? 0 : static_cast<std::size_t>(rng() % n); }

// One edit of any bytes.
inline void binary_edit(std::string& s, std::mt19937_64& rng) {
  switch (rng() % 6) {
    case 0:
      if (!s.empty()) s[pick(rng, s.size())] ^= static_cast<char>(1u << (rng() % 8));
      break;
    case 1: {
      static const unsigned char interesting[] = {0x00, 0xff, 0x7f, 0x80, 0x01, '"', '\\', '[', '{', '-', '.', 'e', '9'};
      if (!s.empty()) s[pick(rng, s.size())] = static_cast<char>(interesting[rng() % sizeof interesting]);
      break;
    }
    case 2: s.resize(pick(rng, s.size() + 1)); break;
    case 3: {  // duplicate a chunk (up to a few records' worth)
      const std::size_t at = pick(rng, s.size()), len = pick(rng, std::min<std::size_t>(512, s.size() - at) + 1);
      s.insert(at, s.substr(at, len));
      break;
    }
    case 4: {
      const std::size_t at = pick(rng, s.size()), len = pick(rng, std::min<std::size_t>(64, s.size() - at) + 1);
      s.erase(at, len);
      break;
    }
    case 5: {
      const std::size_t at = pick(rng, s.size() + 1);
      std::string bytes;
      for (int k = 0; k < 1 + static_cast<int>(rng() % 8); ++k) bytes.push_back(static_cast<char>(rng()));
      s.insert(at, bytes);
      break;
    }
  }
}

inline bool is_number_char(char c) { return (c >= '0' && c <= '9') || c == '-' || c == '+' || c == '.' || c == 'e' || c == 'E'; }

// One edit aware of JSON's tokens.
inline void json_edit(std::string& s, std::mt19937_64& rng) {
  switch (rng() % 5) {
    case 0: {  // a number becomes an extreme one
      static const char* numbers[] = {"1e308", "-1e308", "1e400", "-1e400", "1e-400", "NaN", "-Infinity", "-1", "0",
                                      "-0", "18446744073709551616", "9223372036854775807", "-9223372036854775809",
                                      "4294967295", "4294967296", "1.5", "1e6", "-1e7", "2.5e-324", "0.0"};
      for (int tries = 0; tries < 8 && !s.empty(); ++tries) {
        std::size_t at = pick(rng, s.size());
        if (!(s[at] >= '0' && s[at] <= '9')) continue;
        std::size_t b = at, e = at;
        while (b > 0 && is_number_char(s[b - 1])) --b;
        while (e < s.size() && is_number_char(s[e])) ++e;
        s.replace(b, e - b, numbers[rng() % std::size(numbers)]);
        return;
      }
      break;
    }
    case 1: {  // a string becomes a hostile one
      static const std::string strings[] = {"", "../x", "a/b", "..", ".", "-x", "\\u0000", "\\ud800", "\\n",
                                            std::string(10000, 'a'), "0000000000000000000000000000000g",
                                            "\xc3\x28", "C:x"};
      for (int tries = 0; tries < 8 && !s.empty(); ++tries) {
        const std::size_t open = s.find('"', pick(rng, s.size()));
        if (open == std::string::npos) continue;
        const std::size_t close = s.find('"', open + 1);
        if (close == std::string::npos) continue;
        s.replace(open + 1, close - open - 1, strings[rng() % std::size(strings)]);
        return;
      }
      break;
    }
    case 2: {  // a JSON token inserted
      static const char* tokens[] = {"{", "}", "[", "]", ",", ":", "\"", "null", "true", "-", "0", "{}", "[]", "[[]]",
                                     "{\"a\":1}", "\"\\u"};
      s.insert(pick(rng, s.size() + 1), tokens[rng() % std::size(tokens)]);
      break;
    }
    case 3: {  // deep nesting inserted (or an open one left unclosed)
      // 100 000 levels (would overflow a recursive reader's stack) now and then; they
      // cost ~0.5 MB of input each.
      static const std::size_t depths[] = {3, 40, 300, 3000};
      const std::size_t d = rng() % 10 == 0 ? 100000 : depths[rng() % std::size(depths)];
      const bool closed = rng() % 4 != 0;
      std::string nest;
      if (rng() % 2) {
        nest = std::string(d, '[') + (closed ? std::string(d, ']') : "");
      } else {
        for (std::size_t k = 0; k < d; ++k) nest += "{\"a\":";
        nest += "1";
        if (closed) nest += std::string(d, '}');
      }
      s.insert(pick(rng, s.size() + 1), nest);
      break;
    }
    case 4: {  // a value replaced by null / a container
      static const char* values[] = {"null", "[]", "{}", "\"\"", "true", "[1,2,3]", "[[1,2]]"};
      for (int tries = 0; tries < 8 && !s.empty(); ++tries) {
        const std::size_t colon = s.find(':', pick(rng, s.size()));
        if (colon == std::string::npos) continue;
        std::size_t e = colon + 1;
        while (e < s.size() && s[e] == ' ') ++e;
        std::size_t end = e;
        int depth = 0;
        for (; end < s.size(); ++end) {
          const char c = s[end];
          if (c == '[' || c == '{') ++depth;
          if (c == ']' || c == '}') {
            if (depth == 0) break;
            --depth;
          }
          if (c == ',' && depth == 0) break;
        }
        s.replace(e, end - e, values[rng() % std::size(values)]);
        return;
      }
      break;
    }
  }
}

// 1..4 edits; JSON-aware edits for text formats half of the time.
inline std::string mutate(std::string s, std::mt19937_64& rng, bool text) {
  const int edits = 1 + static_cast<int>(rng() % 4);
  for (int e = 0; e < edits; ++e) {
    if (text && rng() % 2) json_edit(s, rng);
    else binary_edit(s, rng);
  }
  return s;
}

struct Expectation {
  std::string name;                   // the test's label (files saved under it)
  std::string file;                   // every message must contain this (the file named)
  std::vector<std::string> locators;  // ... and one of these (record, field, byte ...)
  bool text = true;                   // JSON-aware mutations
};

struct Stats {
  int executions = 0, parsed = 0, rejected = 0;
  double seconds = 0.0;
};

inline std::string hex_prefix(const std::string& s, std::size_t n = 160) {
  static const char* hex = "0123456789abcdef";
  std::string out;
  for (std::size_t i = 0; i < std::min(n, s.size()); ++i) {
    out += hex[static_cast<unsigned char>(s[i]) >> 4];
    out += hex[static_cast<unsigned char>(s[i]) & 15];
  }
  return out + (s.size() > n ? "..." : "");
}

// Runs `iterations` mutations of the seeds (round robin) through `parse`, which throws
// InputError for a refused input. Stops at the first violation.
inline Stats run(const std::vector<std::string>& seeds, int iterations, std::uint64_t seed, const Expectation& expect,
                 const std::function<void(const std::string&)>& parse) {
  std::mt19937_64 rng(seed);
  Stats stats;
  const auto start = std::chrono::steady_clock::now();
  const auto save = [&](const std::string& input, int i) {
    const auto path = std::filesystem::temp_directory_path() /
                      ("covernet_fuzz_failure_" + expect.name + "_" + std::to_string(i) + ".bin");
    std::ofstream(path, std::ios::binary) << input;
    return path.string();
  };
  for (int i = 0; i < iterations; ++i) {
    // Every 16th input is a seed itself (must parse), the others mutations.
    const std::string& base = seeds[static_cast<std::size_t>(i) % seeds.size()];
    const std::string input = i % 16 == 0 ? base : mutate(base, rng, expect.text);
    const auto t0 = std::chrono::steady_clock::now();
    std::string problem;
    try {
      parse(input);
      ++stats.parsed;
    } catch (const InputError& e) {
      ++stats.rejected;
      const std::string what = e.what();
      bool located = false;
      for (const std::string& l : expect.locators) located = located || what.find(l) != std::string::npos;
      if (what.find(expect.file) == std::string::npos) problem = "the message does not name " + expect.file + ": " + what;
      else if (!located) problem = "the message does not say where: " + what;
      if (i % 16 == 0) problem = "a seed was refused: " + what;
    } catch (const std::exception& e) {
      problem = std::string("an exception other than InputError: ") + e.what();
    } catch (...) {
      problem = "a non-standard exception";
    }
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    if (problem.empty() && s > 5.0) problem = "one input took " + std::to_string(s) + " s";
    ++stats.executions;
    if (!problem.empty()) {
      ADD_FAILURE() << expect.name << " input " << i << " (saved to " << save(input, i) << ", " << input.size()
                    << " bytes, hex " << hex_prefix(input) << "): " << problem.substr(0, 2000);
      break;
    }
  }
  stats.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GT(stats.rejected, 0) << expect.name << ": no mutation was refused (is the parser exercised?)";
  EXPECT_GT(stats.parsed, 0) << expect.name;
  ::testing::Test::RecordProperty("executions", stats.executions);
  ::testing::Test::RecordProperty("parsed", stats.parsed);
  ::testing::Test::RecordProperty("rejected", stats.rejected);
  std::cout << "[fuzz] " << expect.name << ": " << stats.executions << " inputs, " << stats.parsed << " parsed, "
            << stats.rejected << " refused, " << stats.seconds << " s\n";
  return stats;
}

}  // namespace covernet::testing::fuzz
