#include "covernet/io/pickle.hpp"

#include <gtest/gtest.h>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"

namespace covernet::io {
namespace {

std::string from_hex(const std::string& hex) {
  std::string bytes;
  for (std::size_t i = 0; i + 1 < hex.size(); i += 2) {
    bytes.push_back(static_cast<char>(std::stoi(hex.substr(i, 2), nullptr, 16)));
  }
  return bytes;
}

// pickle.dumps([[[1.5, 2]], [(3.0, -4.25)]], protocol=3), as CPython 3.11 writes it.
const std::string kNested = from_hex(
    "80035d7100285d71015d710228473ff80000000000004b0265615d71034740080000000000004"
    "7c01100000000000086710461652e");

// pickle.dumps([[1.0, 2.0]] * 2, protocol=3): the inner list is shared through the memo.
const std::string kShared =
    from_hex("80035d7100285d710128473ff0000000000000474000000000000000656801652e");

TEST(Pickle, ReadsNestedListsTuplesFloatsAndInts) {
  const auto root = parse_pickle(kNested, "nested");
  ASSERT_TRUE(root->is_list());
  ASSERT_EQ(root->list().size(), 2u);
  const auto& first = root->list()[0]->list();
  ASSERT_EQ(first.size(), 1u);
  ASSERT_EQ(first[0]->list().size(), 2u);
  EXPECT_EQ(first[0]->list()[0]->number(), 1.5);
  EXPECT_EQ(first[0]->list()[1]->number(), 2.0);  // BININT1
  const auto& second = root->list()[1]->list();
  ASSERT_EQ(second.size(), 1u);
  EXPECT_EQ(second[0]->list()[0]->number(), 3.0);  // a tuple reads as a list
  EXPECT_EQ(second[0]->list()[1]->number(), -4.25);
}

TEST(Pickle, FollowsMemoReferences) {
  const auto root = parse_pickle(kShared, "shared");
  ASSERT_EQ(root->list().size(), 2u);
  for (const auto& row : root->list()) {
    ASSERT_EQ(row->list().size(), 2u);
    EXPECT_EQ(row->list()[0]->number(), 1.0);
    EXPECT_EQ(row->list()[1]->number(), 2.0);
  }
}

void expect_error(const std::string& bytes, const std::string& fragment) {
  try {
    parse_pickle(bytes, "bad.pkl");
    FAIL() << "expected an InputError containing '" << fragment << "'";
  } catch (const InputError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("bad.pkl"), std::string::npos) << what;
    EXPECT_NE(what.find(fragment), std::string::npos) << what;
  }
}

TEST(Pickle, RejectsOpcodesOutsideNestedNumbers) {
  // pickle.dumps(np.float64(1)) starts with GLOBAL 'numpy.core.multiarray scalar'.
  expect_error(from_hex("8003") + "cnumpy.core.multiarray\nscalar\n",
               "byte 2: unsupported pickle opcode 0x63 ('c')");
  // A dict: EMPTY_DICT '}'.
  expect_error(from_hex("80037d71002e"), "unsupported pickle opcode 0x7d");
}

TEST(Pickle, RejectsTruncationAndTrailingBytes) {
  expect_error(kNested.substr(0, 30), "truncated pickle");
  expect_error(kNested + "x", "trailing bytes after STOP");
  expect_error(from_hex("800368052e"), "memo key 5 was never stored");
  expect_error(from_hex("8003652e"), "no MARK");
}

TEST(Pickle, ReadsThePublishedEpsilon8Set) {
  COVERNET_REQUIRE_SHARED("trajsets/epsilon_8.pkl");
  const auto root = read_pickle(covernet::testing::shared_data() / "trajsets/epsilon_8.pkl");
  ASSERT_EQ(root->list().size(), 64u);
  const auto& first = root->list()[0]->list();
  ASSERT_EQ(first.size(), 12u);
  // The first point of the first trajectory, as Python prints it.
  EXPECT_EQ(first[0]->list()[0]->number(), 4.440892098500626e-16);
  EXPECT_EQ(first[0]->list()[1]->number(), 1.942638635635376);
}

}  // namespace
}  // namespace covernet::io
