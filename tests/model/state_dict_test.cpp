#include "covernet/model/state_dict.hpp"

#include <gtest/gtest.h>

#include <caffe2/serialize/inline_container.h>

#include <fstream>
#include <map>

#include "../support/test_paths.hpp"
#include "covernet/core/error.hpp"

namespace covernet::model {
namespace {

std::filesystem::path fixture(const std::string& name) {
  return std::filesystem::path(COVERNET_SOURCE_DIR) / "tests/model/data" / name;
}

std::string read_error(const std::filesystem::path& p) {
  try {
    read_state_dict(p);
  } catch (const InputError& e) {
    return e.what();
  }
  return "no error";
}

// The bytes of a literal, NULs included (octal escapes: they stop after 3 digits).
template <std::size_t N>
std::string bytes(const char (&s)[N]) {
  return std::string(s, N - 1);
}

// A zip archive as torch.save lays it out, holding `pickle` as data.pkl and `records`.
void write_archive(const std::filesystem::path& path, const std::string& pickle,
                   const std::map<std::string, std::string>& records = {}) {
  std::ofstream out(path, std::ios::binary);
  caffe2::serialize::PyTorchStreamWriter writer([&](const void* data, size_t n) {
    out.write(static_cast<const char*>(data), static_cast<std::streamsize>(n));
    return n;
  });
  writer.writeRecord("data.pkl", pickle.data(), pickle.size());
  for (const auto& [name, bytes] : records) writer.writeRecord(name, bytes.data(), bytes.size());
  writer.writeEndOfFile();
}

// The committed Python fixture (tests/model/make_fixtures.py): an OrderedDict with
// _metadata, several dtypes, a transposed view and two views of one storage.
TEST(StateDict, ReadsWhatPythonTorchSaveWrites) {
  const NamedTensors t = read_state_dict(fixture("python_state_dict.pt"));
  std::vector<std::string> names;
  for (const auto& [n, v] : t) names.push_back(n);
  EXPECT_EQ(names, (std::vector<std::string>{"float32", "float64", "float16", "int64", "view_transposed", "shared_a",
                                             "shared_b"}));
  std::map<std::string, at::Tensor> m(t.begin(), t.end());
  const auto base = at::arange(12, at::kFloat).reshape({3, 4});
  EXPECT_TRUE(at::equal(m["float32"], base));
  EXPECT_EQ(m["float64"].scalar_type(), at::kDouble);
  EXPECT_EQ(m["float64"][0].item<double>(), 0.5);
  EXPECT_EQ(m["float64"][1].item<double>(), -1.25);
  EXPECT_EQ(m["float16"].scalar_type(), at::kHalf);
  EXPECT_TRUE(at::equal(m["float16"].to(at::kFloat), at::tensor({1.5f, 2.0f, -3.0f})));
  EXPECT_EQ(m["int64"].scalar_type(), at::kLong);
  EXPECT_EQ(m["int64"].dim(), 0);
  EXPECT_EQ(m["int64"].item<std::int64_t>(), 7);
  EXPECT_TRUE(at::equal(m["view_transposed"], base.t()));
  EXPECT_TRUE(m["view_transposed"].is_contiguous());
  EXPECT_TRUE(at::equal(m["shared_a"], at::arange(2, 5, at::kFloat)));
  EXPECT_TRUE(at::equal(m["shared_b"], at::arange(6, 10, at::kFloat)));
}

TEST(StateDict, WriteThenReadKeepsNamesOrderDtypesAndValues) {
  const auto dir = covernet::testing::temp_dir("state_dict_round_trip");
  NamedTensors in = {{"z.weight", at::randn({4, 3})},
                     {"a.count", at::tensor(int64_t{12})},
                     {"m.half", at::tensor({0.25f, 8.0f}).to(at::kHalf)},
                     {"t", at::arange(6, at::kDouble).reshape({2, 3}).t()}};
  write_state_dict(dir / "w.pt", in);
  const NamedTensors out = read_state_dict(dir / "w.pt");
  ASSERT_EQ(out.size(), in.size());
  for (std::size_t i = 0; i < in.size(); ++i) {
    EXPECT_EQ(out[i].first, in[i].first);
    EXPECT_EQ(out[i].second.scalar_type(), in[i].second.scalar_type()) << in[i].first;
    EXPECT_TRUE(at::equal(out[i].second, in[i].second)) << in[i].first;
  }
  EXPECT_THROW(write_state_dict(dir / "dup.pt", {{"a", at::zeros({1})}, {"a", at::zeros({1})}}), std::invalid_argument);
  std::filesystem::remove_all(dir);
}

TEST(StateDict, MalformedFilesAreInputErrorsNamingTheFile) {
  const auto dir = covernet::testing::temp_dir("state_dict_errors");
  EXPECT_NE(read_error(dir / "absent.pt").find("absent.pt: cannot open"), std::string::npos);

  { std::ofstream(dir / "legacy.pt") << "\x80\x02legacy pickle"; }
  EXPECT_NE(read_error(dir / "legacy.pt").find("not a zip-format torch.save file"), std::string::npos);

  // A global outside the allowed few is refused before anything is called.
  write_archive(dir / "evil.pt", bytes("\200\002cos\nsystem\nX\002\000\000\000ls\205R."));
  std::string e = read_error(dir / "evil.pt");
  EXPECT_NE(e.find("evil.pt"), std::string::npos) << e;
  EXPECT_NE(e.find("global 'os.system' is not allowed"), std::string::npos) << e;
  EXPECT_NE(e.find("byte 2"), std::string::npos) << e;

  // A storage of 4 floats whose record holds 8 bytes.
  // (pickletools: {'w': _rebuild_tensor_v2(('storage', FloatStorage, '0', 'cpu', 4), 0, (4,), (1,), False, ())})
  const std::string tensor_pickle = bytes(
      "\200\002}(X\001\000\000\000wctorch._utils\n_rebuild_tensor_v2\n((X\007\000\000\000storagectorch\n"
      "FloatStorage\nX\001\000\000\0000X\003\000\000\000cpuK\004tQK\000K\004\205K\001\205\211)tRu.");
  write_archive(dir / "short.pt", tensor_pickle, {{"data/0", std::string(8, '\0')}});
  e = read_error(dir / "short.pt");
  EXPECT_NE(e.find("holds 8 bytes, 16 needed"), std::string::npos) << e;
  // The same pickle with a full record reads as a [4] float tensor.
  write_archive(dir / "ok.pt", tensor_pickle, {{"data/0", std::string(16, '\0')}});
  const NamedTensors ok = read_state_dict(dir / "ok.pt");
  ASSERT_EQ(ok.size(), 1u);
  EXPECT_EQ(ok[0].first, "w");
  EXPECT_TRUE(at::equal(ok[0].second, at::zeros({4})));
  // Without the record at all.
  write_archive(dir / "norecord.pt", tensor_pickle);
  EXPECT_NE(read_error(dir / "norecord.pt").find("storage record 'data/0' is missing"), std::string::npos);

  // A dict holding something else than tensors.
  write_archive(dir / "int.pt", bytes("\200\002}X\001\000\000\000nK\005s."));
  e = read_error(dir / "int.pt");
  EXPECT_NE(e.find("entry 'n' is a int, not a tensor"), std::string::npos) << e;
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace covernet::model
