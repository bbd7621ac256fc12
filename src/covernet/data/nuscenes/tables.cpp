#include "covernet/data/nuscenes/tables.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <iostream>
#include <tuple>
#include <type_traits>

#include "covernet/core/error.hpp"
#include "covernet/core/safe_name.hpp"
#include "covernet/data/nuscenes/detail/memory_hints.hpp"
#include "covernet/data/nuscenes/detail/json_records.hpp"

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

// Fewer bytes than any valid sample_annotation record takes: its three tokens, three
// arrays of numbers and member names come to ~190 (nuScenes' own records are ~440).
constexpr std::size_t kMinAnnotationBytes = 160;

// Room for every record of `f` if each takes at least `min_record_bytes`. Reserving it up
// front spares trainval's big vectors their growth copies (and the fresh pages each copy
// faults in); capacity never touched is never resident, so the over-estimate (~2.7x for
// nuScenes) costs address space only. A smaller file of records just grows as before.
std::size_t capacity_for(const TableFile& f, std::size_t min_record_bytes) {
  std::error_code ec;
  const auto bytes = std::filesystem::file_size(f.path, ec);
  return ec ? 0 : static_cast<std::size_t>(bytes) / min_record_bytes + 1;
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

// Whether a link may be empty ("" or null): prev and next may, other links may not.
enum class Link { kRequired, kMayBeEmpty };

// Resolves a link; nullopt (an empty link) stays kNoRecord when allowed.
RecordIndex resolve(const TableFile& f, std::size_t index, const Token& record_token,
                    const char* field, const std::optional<Token>& target,
                    const TokenIndex& target_index, const char* target_table, Link link) {
  if (!target) {
    if (link == Link::kMayBeEmpty) return kNoRecord;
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

// Resolves records[i]'s prev or next link (either may be empty). Tables list a chain's
// records in order, so the link is usually the record at `guess` (i - 1 or i + 1): tested
// before the hash lookup, which at trainval's size is a cache miss.
template <typename Record>
RecordIndex resolve_neighbour(const TableFile& f, const std::vector<Record>& records, std::size_t i,
                              const char* field, const std::optional<Token>& target, const TokenIndex& index,
                              std::size_t guess) {
  if (target && guess < records.size() && records[guess].token == *target) return static_cast<RecordIndex>(guess);
  return resolve(f, i, records[i].token, field, target, index, f.table.c_str(), Link::kMayBeEmpty);
}

// A record's links to the two ends of its chain in a table read after its own: a
// scene's first and last sample, an instance's first and last annotation.
using ChainEndLinks = std::array<std::optional<Token>, 2>;  // first, last

// Resolves records[i].*first and .*last (both required) once the target is indexed.
template <typename Record>
void link_chain_ends(const TableFile& f, std::vector<Record>& records, const std::vector<ChainEndLinks>& links,
                     RecordIndex Record::*first, const char* first_field, RecordIndex Record::*last,
                     const char* last_field, const TokenIndex& target_index, const char* target_table) {
  for (std::size_t i = 0; i < records.size(); ++i) {
    Record& r = records[i];
    r.*first = resolve(f, i, r.token, first_field, links[i][0], target_index, target_table, Link::kRequired);
    r.*last = resolve(f, i, r.token, last_field, links[i][1], target_index, target_table, Link::kRequired);
  }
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
  const std::span<const double> v = r.number_span(key, N);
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

namespace detail {

// The steps of Tables::load, run in the order declared: each table's links point into
// tables already read and indexed, except in two pairs that name each other, scene <->
// sample and instance <-> sample_annotation. The first of a pair keeps its links to the
// second (scene_links_, instance_links_) until the second is indexed.
class TablesLoader {
 public:
  TablesLoader(const fs::path& dir, const LoadOptions& options, Tables& t)
      : dir_(dir), options_(options), show_progress_(options.show_progress), t_(t) {}

  void read_category();
  void read_log();
  void read_map();
  void read_scene();
  void read_sample();      // then resolves scene -> first / last sample
  void read_instance();
  void read_annotation();  // then resolves instance -> first / last annotation
  void read_ego_pose();
  void index_annotations();

 private:
  using SampleLinks = std::array<std::optional<Token>, 3>;      // scene, prev, next

  // Reads every record of `f` with `read_record` (which appends it to `records`), then
  // indexes their tokens, timed for the progress line.
  template <typename Record, typename ReadRecord>
  TokenIndex read_indexed(const TableFile& f, std::vector<Record>& records, const ReadRecord& read_record) const {
    Timer timer(show_progress_, f);
    read_json_records(f.path, f.table, read_record);
    TokenIndex index = index_tokens(f, records);
    timer.done(records.size());
    return index;
  }

  void link_samples(const TableFile& f, const std::vector<SampleLinks>& links);
  void check_sample_order(const TableFile& f) const;
  void check_annotation_track(std::size_t i) const;
  void check_annotation_order(std::size_t i) const;

  const fs::path& dir_;
  const LoadOptions& options_;
  const bool show_progress_;
  Tables& t_;
  TokenIndex category_index_, log_index_;
  // Kept for the links resolved, and the messages written, after their table is read.
  TableFile scene_file_, instance_file_, annotation_file_;
  std::vector<ChainEndLinks> scene_links_;     // first, last sample
  std::vector<ChainEndLinks> instance_links_;  // first, last annotation
};

void TablesLoader::read_category() {
  category_index_ = read_indexed(table_file(dir_, "category"), t_.category, [&](const FlatRecord& r) {
    t_.category.push_back({r.token("token"), r.text("name")});
  });
}

void TablesLoader::read_log() {
  log_index_ = read_indexed(table_file(dir_, "log"), t_.log, [&](const FlatRecord& r) {
    // The location names the map, and maps/expansion/<location>.json is read: it must
    // be a plain file name.
    const std::string location =
        safe_file_stem(r.text("location"), "field 'location' (a map name)", r.where());
    t_.log.push_back({r.token("token"), location, r.text_or("date_captured", "")});
  });
}

void TablesLoader::read_map() {
  const TableFile f = table_file(dir_, "map");
  read_indexed(f, t_.map, [&](const FlatRecord& r) {
    MapRecord m{r.token("token"), r.text_or("filename", ""), {}};
    for (const std::string& s : r.strings("log_tokens")) {
      const auto lt = Token::parse(s);
      if (!lt) r.fail("log_tokens", "holds '" + s + "', not a token of 32 hex digits");
      m.logs.push_back(resolve(f, r.index(), m.token, "log_tokens", lt, log_index_, "log", Link::kRequired));
    }
    t_.map.push_back(std::move(m));
  });
}

void TablesLoader::read_scene() {
  scene_file_ = table_file(dir_, "scene");
  const TableFile& f = scene_file_;
  t_.scene_index_ = read_indexed(f, t_.scene, [&](const FlatRecord& r) {
    SceneRecord s;
    s.token = r.token("token");
    s.name = r.text("name");
    s.description = r.text_or("description", "");
    s.log = resolve(f, r.index(), s.token, "log_token", r.token("log_token"), log_index_, "log",
                    Link::kRequired);
    s.nbr_samples = count(r, "nbr_samples");
    scene_links_.push_back({r.link("first_sample_token"), r.link("last_sample_token")});
    t_.scene.push_back(std::move(s));
  });
}

void TablesLoader::read_sample() {
  const TableFile f = table_file(dir_, "sample");
  Timer timer(show_progress_, f);
  std::vector<SampleLinks> links;
  read_json_records(f.path, f.table, [&](const FlatRecord& r) {
    SampleRecord s;
    s.token = r.token("token");
    s.timestamp_us = timestamp(r, "timestamp");
    links.push_back({r.link("scene_token"), r.link("prev"), r.link("next")});
    t_.sample.push_back(s);
  });
  t_.sample_index_ = index_tokens(f, t_.sample);
  link_samples(f, links);
  check_sample_order(f);
  link_chain_ends(scene_file_, t_.scene, scene_links_, &SceneRecord::first_sample, "first_sample_token",
                  &SceneRecord::last_sample, "last_sample_token", t_.sample_index_, "sample");
  timer.done(t_.sample.size());
}

void TablesLoader::link_samples(const TableFile& f, const std::vector<SampleLinks>& links) {
  for (std::size_t i = 0; i < t_.sample.size(); ++i) {
    SampleRecord& s = t_.sample[i];
    s.scene = resolve(f, i, s.token, "scene_token", links[i][0], t_.scene_index_, "scene",
                      Link::kRequired);
    s.prev = resolve_neighbour(f, t_.sample, i, "prev", links[i][1], t_.sample_index_, i - 1);
    s.next = resolve_neighbour(f, t_.sample, i, "next", links[i][2], t_.sample_index_, i + 1);
  }
}

// prev strictly earlier, next strictly later: the chains have no cycles, so walking them
// (the helper's past and future) always ends.
void TablesLoader::check_sample_order(const TableFile& f) const {
  for (std::size_t i = 0; i < t_.sample.size(); ++i) {
    const SampleRecord& s = t_.sample[i];
    for (const auto& [field, other, later] : {std::tuple{"prev", s.prev, false}, std::tuple{"next", s.next, true}}) {
      if (other == kNoRecord) continue;
      const std::int64_t there = t_.sample[other].timestamp_us;
      if (later ? there <= s.timestamp_us : there >= s.timestamp_us) {
        throw InputError(located(f.record(i, s.token),
                                 std::string("field '") + field + "' links sample " + t_.sample[other].token.str() +
                                     " of timestamp " + std::to_string(there) + ", not " +
                                     (later ? "later" : "earlier") + " than this sample's " +
                                     std::to_string(s.timestamp_us)));
      }
    }
  }
}

void TablesLoader::read_instance() {
  instance_file_ = table_file(dir_, "instance");
  const TableFile& f = instance_file_;
  t_.instance_index_ = read_indexed(f, t_.instance, [&](const FlatRecord& r) {
    InstanceRecord s;
    s.token = r.token("token");
    s.category = resolve(f, r.index(), s.token, "category_token", r.token("category_token"),
                         category_index_, "category", Link::kRequired);
    s.nbr_annotations = count(r, "nbr_annotations");
    instance_links_.push_back({r.link("first_annotation_token"), r.link("last_annotation_token")});
    t_.instance.push_back(s);
  });
}

namespace {

// sample_annotation.json is scanned on two threads (read_json_records_in_halves), each
// half's records into a part of its own, joined after. Tracks are listed in order, so a
// record's prev is almost always the record before it and its next the one after: those
// are resolved as the records go by (no token kept: the 34 bytes a record of links held
// were 41 MB at trainval's size), and only the others — the ends of the halves, and any
// file that lists tracks out of order — wait for the index.
struct AnnotationPart {
  // A link left to resolve once the table is indexed: records[record].prev or .next
  // (which hold kUnresolved meanwhile), in record order, prev before next.
  struct Pending {
    RecordIndex record;
    bool next;
    Token target;
  };
  std::vector<AnnotationRecord> records;  // prev / next: indices within the part
  std::vector<Pending> pending;
  std::optional<Token> last_next;  // the last record's next, until its follower is read

  void clear() {
    records.clear();
    pending.clear();
    last_next.reset();
  }
  // Adds `a` with r's prev and next, read after the rest of `a` (so that a record's field
  // errors come in the order its fields were always read).
  void add(AnnotationRecord a, const FlatRecord& r);
  void finish() {
    if (last_next) pending.push_back({static_cast<RecordIndex>(records.size() - 1), true, *last_next});
    last_next.reset();
  }
};

constexpr RecordIndex kUnresolved = kNoRecord - 1;  // never a record's index: see AnnotationPart

void AnnotationPart::add(AnnotationRecord a, const FlatRecord& r) {
  const auto i = static_cast<RecordIndex>(records.size());
  if (last_next) {  // the previous record's next: this one?
    if (*last_next == a.token) {
      records.back().next = i;
    } else {
      pending.push_back({i - 1, true, *last_next});
    }
    last_next.reset();
  }
  const std::optional<Token> prev = r.link("prev");
  if (!prev) {
    a.prev = kNoRecord;
  } else if (i > 0 && records.back().token == *prev) {
    a.prev = i - 1;
  } else {
    a.prev = kUnresolved;
    pending.push_back({i, false, *prev});
  }
  last_next = r.link("next");
  a.next = last_next ? kUnresolved : kNoRecord;
  records.push_back(a);
}

template <typename T>
void reserve_huge(std::vector<T>& v, std::size_t n) {
  v.reserve(n);
  advise_huge_pages(v.data(), v.capacity() * sizeof(T));
}

}  // namespace

void TablesLoader::read_annotation() {
  annotation_file_ = table_file(dir_, "sample_annotation");
  const TableFile& f = annotation_file_;
  Timer timer(show_progress_, f);
  std::array<AnnotationPart, 2> parts;
  const std::size_t capacity = capacity_for(f, kMinAnnotationBytes);
  reserve_huge(parts[0].records, capacity);
  // Called from two threads at once, one per half: it reads tables already indexed, and
  // writes its own half's part alone.
  read_json_records_in_halves(
      f.path, f.table, options_.two_threads_from_bytes,
      [&](int half, const FlatRecord& r) {
        AnnotationPart& part = parts[static_cast<std::size_t>(half)];
        if (half == 1 && part.records.capacity() == 0) reserve_huge(part.records, capacity / 2 + 1);
        AnnotationRecord a;
        a.token = r.token("token");
        // A track's records follow one another, each in the sample after the last one's:
        // tried before the hash lookups (tokens are unique, so a match is what the
        // lookup would find).
        const Token sample = r.token("sample_token");
        const RecordIndex next_sample = part.records.empty() ? kNoRecord : part.records.back().sample + 1;
        a.sample = next_sample < t_.sample.size() && t_.sample[next_sample].token == sample
                       ? next_sample
                       : resolve(f, r.index(), a.token, "sample_token", sample, t_.sample_index_, "sample",
                                 Link::kRequired);
        const Token instance = r.token("instance_token");
        const RecordIndex last_instance = part.records.empty() ? kNoRecord : part.records.back().instance;
        a.instance = last_instance != kNoRecord && t_.instance[last_instance].token == instance
                         ? last_instance
                         : resolve(f, r.index(), a.token, "instance_token", instance, t_.instance_index_,
                                   "instance", Link::kRequired);
        a.translation = coordinates<3>(r, "translation");
        a.size_m = box_size(r, "size");
        a.rotation = rotation(r, "rotation");
        part.add(a, r);
      },
      [&] {
        for (AnnotationPart& p : parts) p.clear();
      });
  for (AnnotationPart& p : parts) p.finish();
  // The halves joined: the second's indices move up by the first's size.
  std::vector<AnnotationRecord>& all = t_.sample_annotation;
  all = std::move(parts[0].records);
  std::vector<AnnotationPart::Pending> pending = std::move(parts[0].pending);
  const auto shift = static_cast<RecordIndex>(all.size());
  const auto moved = [shift](RecordIndex i) { return i == kNoRecord || i == kUnresolved ? i : i + shift; };
  // Copied a few MB at a time, each handed back once copied: the second half is never
  // resident twice over (the peak stays what one vector of the table costs).
  static_assert(std::is_trivially_destructible_v<AnnotationRecord>);
  constexpr std::size_t kCopyStep = (std::size_t{4} << 20) / sizeof(AnnotationRecord);
  const std::vector<AnnotationRecord>& tail = parts[1].records;
  for (std::size_t from = 0; from < tail.size(); from += kCopyStep) {
    const std::size_t to = std::min(tail.size(), from + kCopyStep);
    for (std::size_t i = from; i < to; ++i) {
      AnnotationRecord a = tail[i];
      a.prev = moved(a.prev);
      a.next = moved(a.next);
      all.push_back(a);
    }
    release_pages(tail.data() + from, (to - from) * sizeof(AnnotationRecord));
  }
  for (AnnotationPart::Pending p : parts[1].pending) {
    p.record += shift;
    pending.push_back(p);
  }
  parts[1].records = {};
  t_.annotation_index_ = index_tokens(f, all);
  // Record by record (not link all, then check all), so that of several defects the
  // first record's is reported.
  std::size_t next_pending = 0;
  const auto link = [&](std::size_t i, RecordIndex& to, bool next) {
    if (to != kUnresolved) return;
    const AnnotationPart::Pending& p = pending[next_pending++];  // this link's, by construction
    to = resolve_neighbour(f, all, i, next ? "next" : "prev", p.target, t_.annotation_index_,
                           next ? i + 1 : i - 1);
  };
  for (std::size_t i = 0; i < all.size(); ++i) {
    link(i, all[i].prev, false);
    link(i, all[i].next, true);
    check_annotation_track(i);
    check_annotation_order(i);
  }
  link_chain_ends(instance_file_, t_.instance, instance_links_, &InstanceRecord::first_annotation,
                  "first_annotation_token", &InstanceRecord::last_annotation, "last_annotation_token",
                  t_.annotation_index_, "sample_annotation");
  timer.done(all.size());
}

// The devkit walks prev/next and trusts them: a link to another agent would mix two
// tracks into one past, so it is an error here.
void TablesLoader::check_annotation_track(std::size_t i) const {
  const AnnotationRecord& a = t_.sample_annotation[i];
  for (const auto& [field, other] : {std::pair{"prev", a.prev}, std::pair{"next", a.next}}) {
    if (other != kNoRecord && t_.sample_annotation[other].instance != a.instance) {
      throw InputError(located(annotation_file_.record(i, a.token),
                               std::string("field '") + field + "' links annotation " +
                                   t_.sample_annotation[other].token.str() + " of another instance"));
    }
  }
}

// As for samples: prev in an earlier sample, next in a later one (no cycles).
void TablesLoader::check_annotation_order(std::size_t i) const {
  const AnnotationRecord& a = t_.sample_annotation[i];
  const std::int64_t now_us = t_.sample[a.sample].timestamp_us;
  for (const auto& [field, other, later] : {std::tuple{"prev", a.prev, false}, std::tuple{"next", a.next, true}}) {
    if (other == kNoRecord) continue;
    const std::int64_t there = t_.sample[t_.sample_annotation[other].sample].timestamp_us;
    if (later ? there <= now_us : there >= now_us) {
      throw InputError(located(annotation_file_.record(i, a.token),
                               std::string("field '") + field + "' links annotation " +
                                   t_.sample_annotation[other].token.str() + " of a sample at " +
                                   std::to_string(there) + ", not " + (later ? "later" : "earlier") +
                                   " than this annotation's sample at " + std::to_string(now_us)));
    }
  }
}

void TablesLoader::read_ego_pose() {
  const TableFile f = table_file(dir_, "ego_pose");
  Timer timer(show_progress_, f);
  read_json_records(f.path, f.table, [&](const FlatRecord& r) {
    t_.ego_pose.push_back({r.token("token"), timestamp(r, "timestamp"), coordinates<3>(r, "translation"),
                           rotation(r, "rotation")});
  });
  timer.done(t_.ego_pose.size());
}

// Derived indexes: each sample's annotations, then (sample, instance) -> annotation
// sorted sample by sample — within each sample's few dozen, not one sort of all (a
// global sort was 4% of trainval's load); the order, and so the duplicate reported, is
// the global sort's.
void TablesLoader::index_annotations() {
  const std::size_t n_ann = t_.sample_annotation.size();
  std::vector<std::uint32_t> per_sample(t_.sample.size() + 1, 0);
  for (std::size_t i = 0; i < n_ann; ++i) ++per_sample[t_.sample_annotation[i].sample + 1];
  for (std::size_t s = 0; s < t_.sample.size(); ++s) per_sample[s + 1] += per_sample[s];
  t_.sample_anns_begin_ = per_sample;
  t_.sample_anns_.resize(n_ann);
  for (std::size_t i = 0; i < n_ann; ++i) {
    t_.sample_anns_[per_sample[t_.sample_annotation[i].sample]++] = static_cast<RecordIndex>(i);
  }
  t_.instance_sample_.resize(n_ann);
  for (std::size_t s = 0; s < t_.sample.size(); ++s) {
    const auto begin = t_.instance_sample_.begin() + t_.sample_anns_begin_[s];
    const auto end = t_.instance_sample_.begin() + t_.sample_anns_begin_[s + 1];
    for (auto it = begin; it != end; ++it) {
      const RecordIndex a = t_.sample_anns_[static_cast<std::size_t>(it - t_.instance_sample_.begin())];
      *it = {(static_cast<std::uint64_t>(s) << 32) | t_.sample_annotation[a].instance, a};
    }
    std::sort(begin, end);
  }
  for (std::size_t i = 1; i < t_.instance_sample_.size(); ++i) {
    if (t_.instance_sample_[i].first == t_.instance_sample_[i - 1].first) {
      const RecordIndex a = std::max(t_.instance_sample_[i].second, t_.instance_sample_[i - 1].second);
      throw InputError(located(annotation_file_.record(a, t_.sample_annotation[a].token),
                               "a second annotation of the same instance in the same sample"));
    }
  }
}

}  // namespace detail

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
  detail::TablesLoader loader(dir, options, t);
  loader.read_category();
  loader.read_log();
  loader.read_map();
  loader.read_scene();
  loader.read_sample();
  loader.read_instance();
  loader.read_annotation();
  if (options.load_ego_pose) loader.read_ego_pose();
  loader.index_annotations();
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
