#include "covernet/data/nuscenes/tables.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <tuple>

#include "covernet/core/error.hpp"
#include "covernet/core/safe_name.hpp"
#include "covernet/data/nuscenes/json_records.hpp"

namespace covernet::data::nuscenes {

namespace fs = std::filesystem;

namespace {

// Where one table lives and how to name its records in messages.
struct TableFile {
  fs::path path;
  std::string table;

  std::string record(std::size_t index, const Token& token) const {
    return located(path.string(), table + " record " + std::to_string(index) + " (token " +
                                      token.str() + ")");
  }
};

TableFile table_file(const fs::path& dir, const std::string& table) {
  TableFile f{dir / (table + ".json"), table};
  if (!fs::is_regular_file(f.path)) {
    throw InputError(located(f.path.string(), "missing: table '" + table + "' of " +
                                                  dir.filename().string() + " is required"));
  }
  return f;
}

template <typename Record>
TokenIndex index_tokens(const TableFile& f, const std::vector<Record>& records) {
  std::vector<Token> tokens;
  tokens.reserve(records.size());
  for (const Record& r : records) tokens.push_back(r.token);
  TokenIndex index;
  if (const auto dup = index.build(tokens)) {
    throw InputError(located(f.record(*dup, records[*dup].token), "token appears twice in the table"));
  }
  return index;
}

// Resolves a link; nullopt (an empty link) stays kNoRecord when allowed.
RecordIndex resolve(const TableFile& f, std::size_t index, const Token& record_token,
                    const char* field, const std::optional<Token>& target,
                    const TokenIndex& target_index, const char* target_table, bool may_be_empty) {
  if (!target) {
    if (may_be_empty) return kNoRecord;
    throw InputError(located(f.record(index, record_token), std::string("field '") + field +
                                                                "' is empty"));
  }
  const auto found = target_index.find(*target);
  if (!found) {
    throw InputError(located(f.record(index, record_token),
                             std::string("field '") + field + "' names " + target->str() +
                                 ", which is not in " + target_table + ".json"));
  }
  return *found;
}

class Timer {
 public:
  Timer(bool enabled, const TableFile& f) : enabled_(enabled), f_(f) {}
  void done(std::size_t n) const {
    if (!enabled_) return;
    const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::cerr << "loaded " << f_.path.filename().string() << ": " << n << " records in " << s
              << " s\n";
  }

 private:
  bool enabled_;
  const TableFile& f_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

template <std::size_t N>
std::array<double, N> fixed(const FlatRecord& r, const char* key) {
  const std::vector<double> v = r.numbers(key, N);
  std::array<double, N> a{};
  std::copy(v.begin(), v.end(), a.begin());
  return a;
}

// Bounds on values read from the tables. Beyond them nothing is a real recording, and
// downstream arithmetic (timestamp differences, metres to pixels) would overflow.
constexpr double kMaxAbsCoordinateM = 1e6;  // 1000 km from the map origin; nuScenes maps span < 4 km
constexpr double kMaxSizeM = 1e3;           // a box edge; the largest nuScenes objects are ~20 m
constexpr std::int64_t kMaxTimestampUs = std::int64_t{1} << 53;  // ~year 2255; exact as a double
// How far a rotation quaternion's norm may be from 1 (nuScenes: ~1e-16; float32 writers
// ~1e-7). A corrupted one (a flipped exponent bit, a truncated digit) is farther.
constexpr double kQuaternionNormTolerance = 1e-2;

std::string shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Global x, y, z (or any coordinates): finite and within kMaxAbsCoordinateM.
template <std::size_t N>
std::array<double, N> coordinates(const FlatRecord& r, const char* key) {
  const std::array<double, N> a = fixed<N>(r, key);
  for (double v : a) {
    if (std::abs(v) > kMaxAbsCoordinateM) {
      r.fail(key, "holds " + shown(v) + ", farther than 1e6 m from the map origin");
    }
  }
  return a;
}

// width, length, height in metres, each in [0, kMaxSizeM].
std::array<double, 3> box_size(const FlatRecord& r, const char* key) {
  const std::array<double, 3> a = fixed<3>(r, key);
  for (double v : a) {
    if (!(v >= 0.0 && v <= kMaxSizeM)) r.fail(key, "holds " + shown(v) + ", not a size in [0, 1000] m");
  }
  return a;
}

// [w, x, y, z] of norm 1 (within kQuaternionNormTolerance).
std::array<double, 4> rotation(const FlatRecord& r, const char* key) {
  const std::array<double, 4> q = fixed<4>(r, key);
  if (q[0] == 0 && q[1] == 0 && q[2] == 0 && q[3] == 0) r.fail(key, "is the zero quaternion");
  // hypot-like scaling so that 1e200 or 1e-200 components give their true norm.
  const double big = std::max({std::abs(q[0]), std::abs(q[1]), std::abs(q[2]), std::abs(q[3])});
  double sum = 0.0;
  for (double v : q) sum += (v / big) * (v / big);
  const double norm = big * std::sqrt(sum);
  if (!(std::abs(norm - 1.0) <= kQuaternionNormTolerance)) {
    r.fail(key, "has norm " + shown(norm) + "; a rotation quaternion has norm 1");
  }
  return q;
}

// Microseconds since the Unix epoch, in [0, 2^53].
std::int64_t timestamp(const FlatRecord& r, const char* key) {
  const std::int64_t t = r.integer(key);
  if (t < 0 || t > kMaxTimestampUs) {
    r.fail(key, std::to_string(t) + " is not a timestamp in [0, 2^53] microseconds");
  }
  return t;
}

std::uint32_t count(const FlatRecord& r, const char* key) {
  const std::int64_t n = r.integer(key);
  if (n < 0 || n > 0xFFFFFFFFll) r.fail(key, "is not a count");
  return static_cast<std::uint32_t>(n);
}

}  // namespace

Tables Tables::load(const fs::path& dataroot, const std::string& version,
                    const LoadOptions& options) {
  const fs::path dir = dataroot / version;
  if (!fs::is_directory(dir)) {
    throw InputError(located(dir.string(), "no such folder: expected the tables of version '" +
                                               version + "' under the dataroot"));
  }
  Tables t;
  t.dataroot_ = dataroot;
  t.version_ = version;
  const bool show = options.show_progress;

  // category, log, map.
  TokenIndex category_index, log_index;
  {
    const TableFile f = table_file(dir, "category");
    Timer timer(show, f);
    read_json_records(f.path, f.table, [&](const FlatRecord& r) {
      t.category.push_back({r.token("token"), r.text("name")});
    });
    category_index = index_tokens(f, t.category);
    timer.done(t.category.size());
  }
  {
    const TableFile f = table_file(dir, "log");
    Timer timer(show, f);
    read_json_records(f.path, f.table, [&](const FlatRecord& r) {
      // The location names the map, and maps/expansion/<location>.json is read: it must
      // be a plain file name.
      const std::string location =
          safe_file_stem(r.text("location"), "field 'location' (a map name)", r.where());
      t.log.push_back({r.token("token"), location, r.text_or("date_captured", "")});
    });
    log_index = index_tokens(f, t.log);
    timer.done(t.log.size());
  }
  {
    const TableFile f = table_file(dir, "map");
    Timer timer(show, f);
    read_json_records(f.path, f.table, [&](const FlatRecord& r) {
      MapRecord m{r.token("token"), r.text_or("filename", ""), {}};
      for (const std::string& s : r.strings("log_tokens")) {
        const auto lt = Token::parse(s);
        if (!lt) r.fail("log_tokens", "holds '" + s + "', not a token of 32 hex digits");
        m.logs.push_back(resolve(f, r.index(), m.token, "log_tokens", lt, log_index, "log", false));
      }
      t.map.push_back(std::move(m));
    });
    index_tokens(f, t.map);
    timer.done(t.map.size());
  }

  // scene and sample link to each other: read both, then resolve.
  std::vector<std::array<std::optional<Token>, 2>> scene_links;    // first, last sample
  std::vector<std::array<std::optional<Token>, 3>> sample_links;   // scene, prev, next
  const TableFile scene_file = table_file(dir, "scene");
  {
    Timer timer(show, scene_file);
    read_json_records(scene_file.path, scene_file.table, [&](const FlatRecord& r) {
      SceneRecord s;
      s.token = r.token("token");
      s.name = r.text("name");
      s.description = r.text_or("description", "");
      s.log = resolve(scene_file, r.index(), s.token, "log_token", r.token("log_token"), log_index,
                      "log", false);
      s.nbr_samples = count(r, "nbr_samples");
      scene_links.push_back({r.link("first_sample_token"), r.link("last_sample_token")});
      t.scene.push_back(std::move(s));
    });
    t.scene_index_ = index_tokens(scene_file, t.scene);
    timer.done(t.scene.size());
  }
  const TableFile sample_file = table_file(dir, "sample");
  {
    Timer timer(show, sample_file);
    read_json_records(sample_file.path, sample_file.table, [&](const FlatRecord& r) {
      SampleRecord s;
      s.token = r.token("token");
      s.timestamp_us = timestamp(r, "timestamp");
      sample_links.push_back({r.link("scene_token"), r.link("prev"), r.link("next")});
      t.sample.push_back(s);
    });
    t.sample_index_ = index_tokens(sample_file, t.sample);
    for (std::size_t i = 0; i < t.sample.size(); ++i) {
      SampleRecord& s = t.sample[i];
      s.scene = resolve(sample_file, i, s.token, "scene_token", sample_links[i][0], t.scene_index_,
                        "scene", false);
      s.prev = resolve(sample_file, i, s.token, "prev", sample_links[i][1], t.sample_index_,
                       "sample", true);
      s.next = resolve(sample_file, i, s.token, "next", sample_links[i][2], t.sample_index_,
                       "sample", true);
    }
    // prev strictly earlier, next strictly later: the chains have no cycles, so walking
    // them (the helper's past and future) always ends.
    for (std::size_t i = 0; i < t.sample.size(); ++i) {
      const SampleRecord& s = t.sample[i];
      for (const auto& [field, other, later] : {std::tuple{"prev", s.prev, false}, std::tuple{"next", s.next, true}}) {
        if (other == kNoRecord) continue;
        const std::int64_t there = t.sample[other].timestamp_us;
        if (later ? there <= s.timestamp_us : there >= s.timestamp_us) {
          throw InputError(located(sample_file.record(i, s.token),
                                   std::string("field '") + field + "' links sample " + t.sample[other].token.str() +
                                       " of timestamp " + std::to_string(there) + ", not " +
                                       (later ? "later" : "earlier") + " than this sample's " +
                                       std::to_string(s.timestamp_us)));
        }
      }
    }
    for (std::size_t i = 0; i < t.scene.size(); ++i) {
      SceneRecord& s = t.scene[i];
      s.first_sample = resolve(scene_file, i, s.token, "first_sample_token", scene_links[i][0],
                               t.sample_index_, "sample", false);
      s.last_sample = resolve(scene_file, i, s.token, "last_sample_token", scene_links[i][1],
                              t.sample_index_, "sample", false);
    }
    timer.done(t.sample.size());
  }

  // instance and sample_annotation link to each other too.
  std::vector<std::array<std::optional<Token>, 2>> instance_links;  // first, last annotation
  const TableFile instance_file = table_file(dir, "instance");
  {
    Timer timer(show, instance_file);
    read_json_records(instance_file.path, instance_file.table, [&](const FlatRecord& r) {
      InstanceRecord s;
      s.token = r.token("token");
      s.category = resolve(instance_file, r.index(), s.token, "category_token",
                           r.token("category_token"), category_index, "category", false);
      s.nbr_annotations = count(r, "nbr_annotations");
      instance_links.push_back({r.link("first_annotation_token"), r.link("last_annotation_token")});
      t.instance.push_back(s);
    });
    t.instance_index_ = index_tokens(instance_file, t.instance);
    timer.done(t.instance.size());
  }
  const TableFile ann_file = table_file(dir, "sample_annotation");
  {
    Timer timer(show, ann_file);
    std::vector<std::array<std::optional<Token>, 2>> ann_links;  // prev, next
    read_json_records(ann_file.path, ann_file.table, [&](const FlatRecord& r) {
      AnnotationRecord a;
      a.token = r.token("token");
      a.sample = resolve(ann_file, r.index(), a.token, "sample_token", r.token("sample_token"),
                         t.sample_index_, "sample", false);
      a.instance = resolve(ann_file, r.index(), a.token, "instance_token",
                           r.token("instance_token"), t.instance_index_, "instance", false);
      a.translation = coordinates<3>(r, "translation");
      a.size_m = box_size(r, "size");
      a.rotation = rotation(r, "rotation");
      ann_links.push_back({r.link("prev"), r.link("next")});
      t.sample_annotation.push_back(a);
    });
    t.annotation_index_ = index_tokens(ann_file, t.sample_annotation);
    for (std::size_t i = 0; i < t.sample_annotation.size(); ++i) {
      AnnotationRecord& a = t.sample_annotation[i];
      a.prev = resolve(ann_file, i, a.token, "prev", ann_links[i][0], t.annotation_index_,
                       "sample_annotation", true);
      a.next = resolve(ann_file, i, a.token, "next", ann_links[i][1], t.annotation_index_,
                       "sample_annotation", true);
      // The devkit walks prev/next and trusts them: a link to another agent would mix
      // two tracks into one past, so it is an error here.
      for (const auto& [field, other] : {std::pair{"prev", a.prev}, std::pair{"next", a.next}}) {
        if (other != kNoRecord && t.sample_annotation[other].instance != a.instance) {
          throw InputError(located(ann_file.record(i, a.token),
                                   std::string("field '") + field + "' links annotation " +
                                       t.sample_annotation[other].token.str() +
                                       " of another instance"));
        }
      }
      // As for samples: prev in an earlier sample, next in a later one (no cycles).
      const std::int64_t now_us = t.sample[a.sample].timestamp_us;
      for (const auto& [field, other, later] : {std::tuple{"prev", a.prev, false}, std::tuple{"next", a.next, true}}) {
        if (other == kNoRecord) continue;
        const std::int64_t there = t.sample[t.sample_annotation[other].sample].timestamp_us;
        if (later ? there <= now_us : there >= now_us) {
          throw InputError(located(ann_file.record(i, a.token),
                                   std::string("field '") + field + "' links annotation " +
                                       t.sample_annotation[other].token.str() + " of a sample at " +
                                       std::to_string(there) + ", not " + (later ? "later" : "earlier") +
                                       " than this annotation's sample at " + std::to_string(now_us)));
        }
      }
    }
    for (std::size_t i = 0; i < t.instance.size(); ++i) {
      InstanceRecord& s = t.instance[i];
      s.first_annotation = resolve(instance_file, i, s.token, "first_annotation_token",
                                   instance_links[i][0], t.annotation_index_, "sample_annotation", false);
      s.last_annotation = resolve(instance_file, i, s.token, "last_annotation_token",
                                  instance_links[i][1], t.annotation_index_, "sample_annotation", false);
    }
    timer.done(t.sample_annotation.size());
  }

  if (options.load_ego_pose) {
    const TableFile f = table_file(dir, "ego_pose");
    Timer timer(show, f);
    read_json_records(f.path, f.table, [&](const FlatRecord& r) {
      t.ego_pose.push_back({r.token("token"), timestamp(r, "timestamp"), coordinates<3>(r, "translation"),
                            rotation(r, "rotation")});
    });
    timer.done(t.ego_pose.size());
  }

  // Derived indexes: (sample, instance) -> annotation, and each sample's annotations.
  const std::size_t n_ann = t.sample_annotation.size();
  t.instance_sample_.reserve(n_ann);
  std::vector<std::uint32_t> per_sample(t.sample.size() + 1, 0);
  for (std::size_t i = 0; i < n_ann; ++i) {
    const AnnotationRecord& a = t.sample_annotation[i];
    t.instance_sample_.push_back(
        {(static_cast<std::uint64_t>(a.sample) << 32) | a.instance, static_cast<RecordIndex>(i)});
    ++per_sample[a.sample + 1];
  }
  std::sort(t.instance_sample_.begin(), t.instance_sample_.end());
  for (std::size_t i = 1; i < t.instance_sample_.size(); ++i) {
    if (t.instance_sample_[i].first == t.instance_sample_[i - 1].first) {
      const RecordIndex a = std::max(t.instance_sample_[i].second, t.instance_sample_[i - 1].second);
      throw InputError(located(ann_file.record(a, t.sample_annotation[a].token),
                               "a second annotation of the same instance in the same sample"));
    }
  }
  for (std::size_t s = 0; s < t.sample.size(); ++s) per_sample[s + 1] += per_sample[s];
  t.sample_anns_begin_ = per_sample;
  t.sample_anns_.resize(n_ann);
  for (std::size_t i = 0; i < n_ann; ++i) {
    t.sample_anns_[per_sample[t.sample_annotation[i].sample]++] = static_cast<RecordIndex>(i);
  }
  return t;
}

std::optional<RecordIndex> Tables::find_scene_by_name(const std::string& name) const {
  for (std::size_t i = 0; i < scene.size(); ++i) {
    if (scene[i].name == name) return static_cast<RecordIndex>(i);
  }
  return std::nullopt;
}

std::optional<RecordIndex> Tables::annotation_of(RecordIndex inst, RecordIndex smp) const {
  const std::uint64_t key = (static_cast<std::uint64_t>(smp) << 32) | inst;
  const auto it = std::lower_bound(instance_sample_.begin(), instance_sample_.end(),
                                   std::pair<std::uint64_t, RecordIndex>{key, 0});
  if (it == instance_sample_.end() || it->first != key) return std::nullopt;
  return it->second;
}

std::span<const RecordIndex> Tables::annotations_of_sample(RecordIndex s) const {
  return {sample_anns_.data() + sample_anns_begin_[s],
          sample_anns_begin_[s + 1] - sample_anns_begin_[s]};
}

const std::string& Tables::map_name_of_sample(RecordIndex s) const {
  return log[scene[sample[s].scene].log].location;
}

const std::string& Tables::category_of_annotation(RecordIndex a) const {
  return category[instance[sample_annotation[a].instance].category].name;
}

}  // namespace covernet::data::nuscenes
