// covernet._covernet, the nuScenes part (covernet.nuscenes): a loaded dataroot, the
// prediction splits, agent samples and split futures, over covernet::data::nuscenes.
//
// - An AgentSample's arrays (past/future points, translation, rotation) are read-only
//   float64 views into the C++ sample, which the view keeps alive: no copy.
// - Kinematics the devkit gives as NaN are NaN here too (the C++ side holds an empty
//   optional), so `np.isnan(s.speed_mps)` is the devkit's test.
// - Records (`record(table, token)`) are dicts with the devkit's keys, for the drop-in
//   (covernet/devkit): '' for an empty link, as in the table files.

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <limits>
#include <memory>
#include <optional>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "bindings.hpp"
#include "covernet/core/error.hpp"
#include "covernet/data/agent_sample.hpp"
#include "covernet/data/nuscenes/futures.hpp"
#include "covernet/data/nuscenes/helper_json.hpp"
#include "covernet/data/nuscenes/predict_helper.hpp"
#include "covernet/data/nuscenes/split.hpp"
#include "covernet/data/nuscenes/tables.hpp"

namespace covernet_python {

namespace {

namespace ns = covernet::data::nuscenes;
using covernet::InputError;
using covernet::data::AgentSample;
using covernet::geometry::Vec2;

// The views below read these structs as plain arrays of doubles.
static_assert(sizeof(Vec2) == 2 * sizeof(double) && std::is_standard_layout_v<Vec2>);
static_assert(sizeof(covernet::geometry::Quaternion) == 4 * sizeof(double) &&
              std::is_standard_layout_v<covernet::geometry::Quaternion>);

// float64 [n, 2] read-only view of `points`, kept alive by `owner`.
py::array_t<double> points_view(const std::vector<Vec2>& points, const py::object& owner) {
  const auto n = static_cast<py::ssize_t>(points.size());
  if (n == 0) return read_only(py::array_t<double>(std::vector<py::ssize_t>{0, 2}));
  const std::vector<py::ssize_t> strides{static_cast<py::ssize_t>(sizeof(Vec2)), static_cast<py::ssize_t>(sizeof(double))};
  return read_only(py::array_t<double>({n, py::ssize_t{2}}, strides, &points.front().x, owner));
}

// float64 [n] read-only view of n doubles at `data`, kept alive by `owner`.
py::array_t<double> doubles_view(const double* data, py::ssize_t n, const py::object& owner) {
  return read_only(py::array_t<double>({n}, {static_cast<py::ssize_t>(sizeof(double))}, data, owner));
}

double or_nan(const std::optional<double>& v) { return v ? *v : std::numeric_limits<double>::quiet_NaN(); }

ns::AgentSampleOptions sample_options(double past_s, double future_s, double max_time_diff_s) {
  ns::AgentSampleOptions o;
  o.past_s = past_s;
  o.future_s = future_s;
  o.max_time_diff_s = max_time_diff_s;
  if (const std::string why = o.validate(); !why.empty()) throw InputError(why);
  return o;
}

std::string link(const ns::Token& token) { return token.str(); }
template <class Table>
std::string link(const Table& table, ns::RecordIndex i) {
  return i == ns::kNoRecord ? std::string() : table[i].token.str();
}

// The record of `table` with `token` as the devkit's NuScenes.get returns it (the fields
// the tables keep: tables.hpp); None when the token is not in the table.
py::object record(const Dataset& d, const std::string& table, const std::string& token_text) {
  const ns::Tables& t = *d.tables;
  const std::optional<ns::Token> token = ns::Token::parse(token_text);
  auto find_linear = [&](const auto& records) -> std::optional<ns::RecordIndex> {
    if (!token) return std::nullopt;
    for (std::size_t i = 0; i < records.size(); ++i) {
      if (records[i].token == *token) return static_cast<ns::RecordIndex>(i);
    }
    return std::nullopt;
  };
  if (table == "sample_annotation") {
    const auto i = token ? t.find_annotation(*token) : std::nullopt;
    if (!i) return py::none();
    const ns::AnnotationRecord& a = t.sample_annotation[*i];
    py::dict r;
    r["token"] = link(a.token);
    r["sample_token"] = link(t.sample, a.sample);
    r["instance_token"] = link(t.instance, a.instance);
    r["translation"] = py::cast(std::vector<double>(a.translation.begin(), a.translation.end()));
    r["size"] = py::cast(std::vector<double>(a.size_m.begin(), a.size_m.end()));
    r["rotation"] = py::cast(std::vector<double>(a.rotation.begin(), a.rotation.end()));
    r["prev"] = link(t.sample_annotation, a.prev);
    r["next"] = link(t.sample_annotation, a.next);
    r["category_name"] = t.category_of_annotation(*i);
    return r;
  }
  if (table == "sample") {
    const auto i = token ? t.find_sample(*token) : std::nullopt;
    if (!i) return py::none();
    const ns::SampleRecord& s = t.sample[*i];
    py::list anns;
    for (const ns::RecordIndex a : t.annotations_of_sample(*i)) anns.append(t.sample_annotation[a].token.str());
    py::dict r;
    r["token"] = link(s.token);
    r["timestamp"] = s.timestamp_us;
    r["scene_token"] = link(t.scene, s.scene);
    r["prev"] = link(t.sample, s.prev);
    r["next"] = link(t.sample, s.next);
    r["anns"] = anns;
    return r;
  }
  if (table == "instance") {
    const auto i = token ? t.find_instance(*token) : std::nullopt;
    if (!i) return py::none();
    const ns::InstanceRecord& s = t.instance[*i];
    py::dict r;
    r["token"] = link(s.token);
    r["category_token"] = link(t.category, s.category);
    r["nbr_annotations"] = s.nbr_annotations;
    r["first_annotation_token"] = link(t.sample_annotation, s.first_annotation);
    r["last_annotation_token"] = link(t.sample_annotation, s.last_annotation);
    return r;
  }
  if (table == "scene") {
    const auto i = token ? t.find_scene(*token) : std::nullopt;
    if (!i) return py::none();
    const ns::SceneRecord& s = t.scene[*i];
    py::dict r;
    r["token"] = link(s.token);
    r["name"] = s.name;
    r["description"] = s.description;
    r["log_token"] = link(t.log, s.log);
    r["nbr_samples"] = s.nbr_samples;
    r["first_sample_token"] = link(t.sample, s.first_sample);
    r["last_sample_token"] = link(t.sample, s.last_sample);
    return r;
  }
  if (table == "log") {  // a handful of records: a scan
    const auto i = find_linear(t.log);
    if (!i) return py::none();
    py::dict r;
    r["token"] = link(t.log[*i].token);
    r["location"] = t.log[*i].location;
    r["date_captured"] = t.log[*i].date_captured;
    return r;
  }
  if (table == "category") {
    const auto i = find_linear(t.category);
    if (!i) return py::none();
    py::dict r;
    r["token"] = link(t.category[*i].token);
    r["name"] = t.category[*i].name;
    return r;
  }
  throw InputError("table '" + table +
                   "': covernet keeps sample_annotation, sample, instance, scene, log and category "
                   "(the prediction task reads no other)");
}

std::vector<std::string> tokens_of(const auto& records) {
  std::vector<std::string> out;
  out.reserve(records.size());
  for (const auto& r : records) out.push_back(r.token.str());
  return out;
}

// (tokens, futures [N, horizon, 2] float32, states [N, 3] float32, skipped_short,
// skipped_map, (unknown speed, acceleration, yaw rate)): `covernet nuscenes futures`.
py::tuple futures(const Dataset& d, const std::vector<std::string>& tokens, std::size_t horizon, double future_s,
                  double max_time_diff_s, const std::vector<std::string>& only_maps,
                  const std::vector<std::string>& except_maps) {
  ns::FutureSetOptions o;
  o.horizon = horizon;
  o.future_s = future_s;
  o.max_time_diff_s = max_time_diff_s;
  o.only_maps = only_maps;
  o.except_maps = except_maps;
  ns::SplitFutures f;
  {
    py::gil_scoped_release release;
    f = ns::collect_futures(d.helper, tokens, o);
  }
  const auto n = static_cast<py::ssize_t>(f.tokens.size());
  const auto h = static_cast<py::ssize_t>(f.horizon > 0 ? f.horizon : horizon);
  return py::make_tuple(f.tokens, owning_array(std::move(f.futures), {n, h, 2}), owning_array(std::move(f.states), {n, 3}),
                        f.skipped_short, f.skipped_map,
                        py::make_tuple(f.unknown_states[0], f.unknown_states[1], f.unknown_states[2]));
}

}  // namespace

void bind_nuscenes(py::module_& m) {
  // ---- splits (no tables needed) ----------------------------------------------------
  m.def(
      "load_prediction_split",
      [](const std::string& dataroot, const std::string& name) {
        ns::PredictionSplit split;
        {
          py::gil_scoped_release release;
          split = reading_files([&] { return ns::load_prediction_split(dataroot, name); });
        }
        return py::make_tuple(split.name, split.source, split.scenes, split.tokens);
      },
      py::arg("dataroot"), py::arg("name"),
      "(name, source, scenes, tokens) of a prediction split (data/nuscenes/split.hpp).");
  m.def(
      "available_split_names",
      [](const std::string& dataroot) {
        py::gil_scoped_release release;
        return ns::available_split_names(dataroot);
      },
      py::arg("dataroot"), "The split names a dataroot offers: the official ones plus its splits.json's.");

  // ---- agent samples ----------------------------------------------------------------
  py::class_<AgentSample, std::shared_ptr<AgentSample>>(
      m, "AgentSample", "One agent at one sample: the devkit PredictHelper's quantities (data/agent_sample.hpp).")
      .def_property_readonly("instance_token", [](const AgentSample& s) { return s.instance_token; })
      .def_property_readonly("sample_token", [](const AgentSample& s) { return s.sample_token; })
      .def_property_readonly("token", &AgentSample::token)
      .def_property_readonly("category", [](const AgentSample& s) { return s.category; })
      .def_property_readonly("map_name", [](const AgentSample& s) { return s.map_name; })
      .def_property_readonly("translation",
                             [](const py::object& self) {
                               const auto& s = self.cast<const AgentSample&>();
                               return doubles_view(s.translation.data(), 3, self);
                             })
      .def_property_readonly("rotation",
                             [](const py::object& self) {
                               const auto& s = self.cast<const AgentSample&>();
                               return doubles_view(&s.rotation.w, 4, self);
                             })
      .def_property_readonly("yaw_rad", [](const AgentSample& s) { return s.yaw_rad; })
      .def_property_readonly(
          "past_agent", [](const py::object& self) { return points_view(self.cast<const AgentSample&>().past_agent, self); })
      .def_property_readonly(
          "past_global", [](const py::object& self) { return points_view(self.cast<const AgentSample&>().past_global, self); })
      .def_property_readonly(
          "future_agent",
          [](const py::object& self) { return points_view(self.cast<const AgentSample&>().future_agent, self); })
      .def_property_readonly(
          "future_global",
          [](const py::object& self) { return points_view(self.cast<const AgentSample&>().future_global, self); })
      .def_property_readonly("speed_mps", [](const AgentSample& s) { return or_nan(s.speed_mps); })
      .def_property_readonly("acceleration_mps2", [](const AgentSample& s) { return or_nan(s.acceleration_mps2); })
      .def_property_readonly("heading_change_rate_radps",
                             [](const AgentSample& s) { return or_nan(s.heading_change_rate_radps); })
      .def(
          "model_kinematics",
          [](const AgentSample& s) {
            const covernet::data::ModelKinematics k = covernet::data::model_input_kinematics(s);
            std::vector<float> v{k.speed_mps, k.acceleration_mps2, k.heading_change_rate_radps,
                                 k.speed_valid, k.acceleration_valid, k.heading_change_rate_valid};
            return owning_array(std::move(v), {6});
          },
          "float32 [6]: speed, acceleration, yaw rate (NaN as 0), then their validity flags (1 known, 0 NaN).")
      .def(
          "helper_record_json", [](const AgentSample& s) { return ns::helper_record_json(s).dump(); },
          "The record `covernet nuscenes helper` writes for this sample, as JSON text.");

  // ---- a loaded dataroot --------------------------------------------------------------
  py::class_<Dataset, std::shared_ptr<Dataset>>(m, "Dataset", "A nuScenes dataroot's tables (data/nuscenes/tables.hpp).")
      .def_static(
          "load",
          [](const std::string& dataroot, const std::string& version, bool load_ego_pose) {
            ns::LoadOptions o;
            o.load_ego_pose = load_ego_pose;
            py::gil_scoped_release release;
            return std::make_shared<Dataset>(reading_files([&] { return ns::Tables::load(dataroot, version, o); }));
          },
          py::arg("dataroot"), py::arg("version"), py::arg("load_ego_pose"))
      .def_property_readonly("dataroot", [](const Dataset& d) { return d.tables->dataroot().string(); })
      .def_property_readonly("version", [](const Dataset& d) { return d.tables->version(); })
      .def("counts",
           [](const Dataset& d) {
             const ns::Tables& t = *d.tables;
             py::dict c;
             c["scenes"] = t.scene.size();
             c["samples"] = t.sample.size();
             c["sample_annotations"] = t.sample_annotation.size();
             c["instances"] = t.instance.size();
             c["categories"] = t.category.size();
             c["logs"] = t.log.size();
             c["ego_poses"] = t.ego_pose.size();
             return c;
           })
      .def("maps",
           [](const Dataset& d) {
             std::set<std::string> maps;
             for (const auto& log : d.tables->log) maps.insert(log.location);
             return std::vector<std::string>(maps.begin(), maps.end());
           })
      .def("scene_names",
           [](const Dataset& d) {
             std::vector<std::string> out;
             for (const auto& s : d.tables->scene) out.push_back(s.name);
             return out;
           })
      .def("tokens", [](const Dataset& d, const std::string& table) -> std::vector<std::string> {
        const ns::Tables& t = *d.tables;
        if (table == "sample_annotation") return tokens_of(t.sample_annotation);
        if (table == "sample") return tokens_of(t.sample);
        if (table == "instance") return tokens_of(t.instance);
        if (table == "scene") return tokens_of(t.scene);
        if (table == "log") return tokens_of(t.log);
        if (table == "category") return tokens_of(t.category);
        throw InputError("table '" + table + "': covernet keeps sample_annotation, sample, instance, scene, log and category");
      })
      .def("record", &record, py::arg("table"), py::arg("token"))
      .def(
          "annotation_token",
          [](const Dataset& d, const std::string& instance, const std::string& sample) -> py::object {
            const auto i = ns::Token::parse(instance), s = ns::Token::parse(sample);
            if (!i || !s) return py::none();
            const auto ii = d.tables->find_instance(*i), si = d.tables->find_sample(*s);
            if (!ii || !si) return py::none();
            const auto a = d.tables->annotation_of(*ii, *si);
            if (!a) return py::none();
            return py::str(d.tables->sample_annotation[*a].token.str());
          },
          py::arg("instance_token"), py::arg("sample_token"))
      .def(
          "map_name_of_sample",
          [](const Dataset& d, const std::string& sample) {
            const auto s = ns::Token::parse(sample);
            const auto i = s ? d.tables->find_sample(*s) : std::nullopt;
            if (!i) throw InputError("sample token '" + sample + "' is not in " + d.tables->version() + "/sample.json");
            return d.tables->map_name_of_sample(*i);
          },
          py::arg("sample_token"))
      .def(
          "agent_sample",
          [](const Dataset& d, const std::string& token, double past_s, double future_s, double max_time_diff_s) {
            const ns::AgentSampleOptions o = sample_options(past_s, future_s, max_time_diff_s);
            py::gil_scoped_release release;
            return std::make_shared<AgentSample>(d.helper.agent_sample(token, o));
          },
          py::arg("token"), py::arg("past_s"), py::arg("future_s"), py::arg("max_time_diff_s"))
      .def(
          "agent_samples",
          [](const Dataset& d, const std::vector<std::string>& tokens, double past_s, double future_s,
             double max_time_diff_s) {
            const ns::AgentSampleOptions o = sample_options(past_s, future_s, max_time_diff_s);
            std::vector<std::shared_ptr<AgentSample>> out;
            out.reserve(tokens.size());
            py::gil_scoped_release release;
            for (const std::string& token : tokens) out.push_back(std::make_shared<AgentSample>(d.helper.agent_sample(token, o)));
            return out;
          },
          py::arg("tokens"), py::arg("past_s"), py::arg("future_s"), py::arg("max_time_diff_s"))
      .def("futures", &futures, py::arg("tokens"), py::arg("horizon"), py::arg("future_s"), py::arg("max_time_diff_s"),
           py::arg("only_maps"), py::arg("except_maps"));
}

}  // namespace covernet_python
