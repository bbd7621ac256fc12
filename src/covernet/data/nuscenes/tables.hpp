#pragma once
// The nuScenes tables of a dataroot (DIR/VERSION/*.json), held as compact records with
// links resolved to record indices. Loaded: category, log, map, scene, sample,
// instance, sample_annotation, and (optionally) ego_pose. Not loaded: sample_data,
// calibrated_sensor, sensor, attribute, visibility — the prediction task never reads
// them, and trainval's sample_data alone is larger than everything we keep.
//
// Every link (scene -> log, sample -> scene, annotation -> sample / instance / prev /
// next, instance -> category / first / last annotation) is checked: a dangling token
// is an InputError naming the file, table, record and field.

#include <array>
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "covernet/data/nuscenes/token.hpp"

namespace covernet::data::nuscenes {

struct CategoryRecord {
  Token token;
  std::string name;  // e.g. "vehicle.car"
};

struct LogRecord {
  Token token;
  std::string location;  // the map name, e.g. "boston-seaport"
  std::string date_captured;
};

struct MapRecord {
  Token token;
  std::string filename;  // e.g. "maps/<token>.png"
  std::vector<RecordIndex> logs;
};

struct SceneRecord {
  Token token;
  std::string name;  // e.g. "scene-0103"
  std::string description;
  RecordIndex log = kNoRecord;
  RecordIndex first_sample = kNoRecord, last_sample = kNoRecord;
  std::uint32_t nbr_samples = 0;
};

struct SampleRecord {
  Token token;
  std::int64_t timestamp_us = 0;  // microseconds since the Unix epoch
  RecordIndex scene = kNoRecord;
  RecordIndex prev = kNoRecord, next = kNoRecord;
};

struct InstanceRecord {
  Token token;
  RecordIndex category = kNoRecord;
  RecordIndex first_annotation = kNoRecord, last_annotation = kNoRecord;
  std::uint32_t nbr_annotations = 0;
};

struct AnnotationRecord {
  Token token;
  RecordIndex sample = kNoRecord, instance = kNoRecord;
  RecordIndex prev = kNoRecord, next = kNoRecord;
  std::array<double, 3> translation{};  // global x, y, z, m
  std::array<double, 3> size_m{};       // width, length, height, m
  std::array<double, 4> rotation{};     // global, [w, x, y, z]
};

struct EgoPoseRecord {
  Token token;
  std::int64_t timestamp_us = 0;
  std::array<double, 3> translation{};
  std::array<double, 4> rotation{};
};

struct LoadOptions {
  // trainval's ego_pose.json holds ~2.6 M poses the prediction task does not need.
  bool load_ego_pose = false;
  bool show_progress = false;  // a line per table on stderr
  // sample_annotation.json is scanned on two threads from this size on (mini's, ~9 MB,
  // and up); below it a thread's start costs more than half the scan saves. The records,
  // and every error and its message, are the same either way (json_records.hpp);
  // SIZE_MAX reads it on the calling thread alone.
  std::size_t two_threads_from_bytes = std::size_t{4} << 20;
};

namespace detail {
class TablesLoader;  // the steps of Tables::load (tables.cpp)
}

class Tables {
 public:
  // Loads DIR/VERSION/*.json. Throws InputError for a missing table file, malformed
  // JSON, a record missing a field, a duplicated token or a dangling link.
  static Tables load(const std::filesystem::path& dataroot, const std::string& version,
                     const LoadOptions& options = {});

  const std::filesystem::path& dataroot() const { return dataroot_; }
  const std::string& version() const { return version_; }

  std::vector<CategoryRecord> category;
  std::vector<LogRecord> log;
  std::vector<MapRecord> map;
  std::vector<SceneRecord> scene;
  std::vector<SampleRecord> sample;
  std::vector<InstanceRecord> instance;
  std::vector<AnnotationRecord> sample_annotation;
  std::vector<EgoPoseRecord> ego_pose;  // empty unless LoadOptions::load_ego_pose

  std::optional<RecordIndex> find_scene(const Token& t) const { return scene_index_.find(t); }
  std::optional<RecordIndex> find_sample(const Token& t) const { return sample_index_.find(t); }
  std::optional<RecordIndex> find_instance(const Token& t) const { return instance_index_.find(t); }
  std::optional<RecordIndex> find_annotation(const Token& t) const { return annotation_index_.find(t); }
  std::optional<RecordIndex> find_scene_by_name(const std::string& name) const;

  // The annotation of `instance` in `sample` (the devkit's inst_sample_to_ann).
  std::optional<RecordIndex> annotation_of(RecordIndex instance, RecordIndex sample) const;
  // All annotations of a sample, in file order (the devkit's sample['anns'] order).
  std::span<const RecordIndex> annotations_of_sample(RecordIndex sample) const;

  // The map (log location) a sample was recorded on.
  const std::string& map_name_of_sample(RecordIndex sample) const;
  const std::string& category_of_annotation(RecordIndex annotation) const;
  std::int64_t timestamp_of_annotation_us(RecordIndex a) const {
    return sample[sample_annotation[a].sample].timestamp_us;
  }

 private:
  friend class detail::TablesLoader;

  std::filesystem::path dataroot_;
  std::string version_;
  TokenIndex scene_index_, sample_index_, instance_index_, annotation_index_;
  // (sample << 32 | instance) -> annotation, sorted by key.
  std::vector<std::pair<std::uint64_t, RecordIndex>> instance_sample_;
  // CSR lists: annotations of sample s are sample_anns_[sample_anns_begin_[s] ..
  // sample_anns_begin_[s + 1]).
  std::vector<std::uint32_t> sample_anns_begin_;
  std::vector<RecordIndex> sample_anns_;
};

}  // namespace covernet::data::nuscenes
