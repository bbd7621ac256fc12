#include "covernet/data/nuscenes/map_expansion.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "covernet/core/error.hpp"
#include "covernet/core/safe_name.hpp"
#include "covernet/io/atomic_file.hpp"
#include "covernet/io/json_file.hpp"

namespace covernet::data::nuscenes {

namespace fs = std::filesystem;
using geometry::Vec2;
using nlohmann::json;

namespace {

constexpr std::array<std::string_view, kMapLayerCount> kLayerNames = {
    "drivable_area", "road_segment", "road_block",   "lane",         "ped_crossing", "walkway",
    "stop_line",     "carpark_area", "lane_connector", "road_divider", "lane_divider", "traffic_light"};

// A grid cell of 20 m: about a lane's width times a few, so a raster's 50 m x 50 m view
// touches ~9 cells and a lane polygon a handful.
constexpr double kCellSizeM = 20.0;

// Bounds on what a map file may hold. Beyond them nothing is a real map, and the
// geometry downstream (metres to pixels, discretisation counts) would overflow.
constexpr double kMaxAbsCoordinateM = 1e6;  // 1000 km from the origin; nuScenes maps span < 4 km
constexpr double kMaxSegmentLengthM = 1e4;  // one arcline segment; nuScenes' are ~1 m
constexpr double kMinRadiusM = 1e-3;        // an arcline radius (nuScenes' smallest ~5 m)

std::string shown(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// Messages "<file>: <what>: <problem>".
class Where {
 public:
  explicit Where(std::string file) : file_(std::move(file)) {}
  [[noreturn]] void fail(const std::string& record, const std::string& problem) const {
    throw InputError(located(located(file_, record), problem));
  }
  const json& field(const json& rec, const char* key, const std::string& record) const {
    if (!rec.is_object()) fail(record, "is not an object");
    const auto it = rec.find(key);
    if (it == rec.end()) fail(record, std::string("field '") + key + "' is missing");
    return *it;
  }
  std::string text(const json& rec, const char* key, const std::string& record) const {
    const json& v = field(rec, key, record);
    if (!v.is_string()) fail(record, std::string("field '") + key + "' is not a string");
    return v.get<std::string>();
  }
  double number(const json& v, const std::string& record, const char* what) const {
    if (!v.is_number()) fail(record, std::string(what) + " is not a number");
    const double x = v.get<double>();
    if (!std::isfinite(x)) fail(record, std::string(what) + " is not finite");
    return x;
  }
  // A coordinate in metres: finite and within kMaxAbsCoordinateM of the origin.
  double coordinate(const json& v, const std::string& record, const char* what) const {
    const double x = number(v, record, what);
    if (std::abs(x) > kMaxAbsCoordinateM) {
      fail(record, std::string(what) + " = " + shown(x) + " is farther than 1e6 m from the map origin");
    }
    return x;
  }
  std::vector<std::string> strings(const json& rec, const char* key, const std::string& record) const {
    const json& v = field(rec, key, record);
    if (!v.is_array()) fail(record, std::string("field '") + key + "' is not a list");
    std::vector<std::string> out;
    for (const json& s : v) {
      if (!s.is_string()) fail(record, std::string("field '") + key + "' holds a non-string");
      out.push_back(s.get<std::string>());
    }
    return out;
  }
  const json& layer(const json& doc, std::string_view name) const {
    const auto it = doc.find(std::string(name));
    if (it == doc.end()) {
      throw InputError(located(file_, "layer '" + std::string(name) +
                                          "' is missing (v1.3 has every layer; an empty one is [])"));
    }
    return *it;
  }
  const json& list_layer(const json& doc, std::string_view name) const {
    const json& layer = this->layer(doc, name);
    if (!layer.is_array()) throw InputError(located(file_, "layer '" + std::string(name) + "' is not a list"));
    return layer;
  }
  const json& object_layer(const json& doc, std::string_view name) const {
    const json& layer = this->layer(doc, name);
    if (!layer.is_object()) throw InputError(located(file_, "layer '" + std::string(name) + "' is not an object"));
    return layer;
  }

 private:
  std::string file_;
};

std::string record_name(std::string_view layer, const json& rec, std::size_t index) {
  if (rec.is_object()) {
    if (const auto it = rec.find("token"); it != rec.end() && it->is_string()) {
      return std::string(layer) + " " + it->get<std::string>();
    }
  }
  return std::string(layer) + " record " + std::to_string(index);
}

// Liang-Barsky: does segment a-b touch the closed box?
bool segment_touches_box(Vec2 a, Vec2 b, const Box& box) {
  double t0 = 0.0, t1 = 1.0;
  const double dx = b.x - a.x, dy = b.y - a.y;
  const auto clip = [&](double p, double q) {
    if (p == 0.0) return q >= 0.0;
    const double r = q / p;
    if (p < 0.0) {
      if (r > t1) return false;
      if (r > t0) t0 = r;
    } else {
      if (r < t0) return false;
      if (r < t1) t1 = r;
    }
    return true;
  };
  return clip(-dx, a.x - box.x_min) && clip(dx, box.x_max - a.x) && clip(-dy, a.y - box.y_min) &&
         clip(dy, box.y_max - a.y) && t0 <= t1;
}

bool ring_contains(const std::vector<Vec2>& ring, Vec2 p) {
  bool inside = false;
  for (std::size_t i = 0, j = ring.size() - 1; i < ring.size(); j = i++) {
    const Vec2 a = ring[i], b = ring[j];
    if ((a.y > p.y) != (b.y > p.y) && p.x < (b.x - a.x) * (p.y - a.y) / (b.y - a.y) + a.x) {
      inside = !inside;
    }
  }
  return inside;
}

bool ring_touches_box(const std::vector<Vec2>& ring, const Box& box) {
  for (std::size_t i = 0; i < ring.size(); ++i) {
    if (segment_touches_box(ring[i], ring[(i + 1) % ring.size()], box)) return true;
  }
  return false;
}

json parse_map_document(const fs::path& json_path) {
  const std::string file = json_path.string();
  const std::string text = io::read_file(json_path);
  try {
    return json::parse(text);
  } catch (const json::parse_error& e) {
    throw InputError(located(file, "malformed JSON near byte " + std::to_string(e.byte)));
  } catch (const json::out_of_range& e) {
    throw InputError(located(file, io::json_number_overflow_message(text, e)));
  }
}

using NodeTable = std::unordered_map<std::string, Vec2>;  // node token -> global x, y (m)

NodeTable read_nodes(const Where& where, const json& doc) {
  NodeTable nodes;
  const json& layer = where.list_layer(doc, "node");
  nodes.reserve(layer.size());
  for (std::size_t i = 0; i < layer.size(); ++i) {
    const std::string rec = record_name("node", layer[i], i);
    const std::string token = where.text(layer[i], "token", rec);
    nodes[token] = {where.coordinate(where.field(layer[i], "x", rec), rec, "x"),
                    where.coordinate(where.field(layer[i], "y", rec), rec, "y")};
  }
  return nodes;
}

std::vector<Vec2> resolve_nodes(const Where& where, const NodeTable& nodes,
                                const std::vector<std::string>& tokens, const std::string& rec) {
  std::vector<Vec2> out;
  out.reserve(tokens.size());
  for (const std::string& t : tokens) {
    const auto it = nodes.find(t);
    if (it == nodes.end()) where.fail(rec, "node " + t + " is not in 'node'");
    out.push_back(it->second);
  }
  return out;
}

Box bounds_of(const std::vector<Vec2>& points) {
  Box b = Box::empty();
  for (Vec2 v : points) b.extend(v);
  return b;
}

MapPolygon read_polygon(const Where& where, const NodeTable& nodes, const json& record,
                        const std::string& rec) {
  MapPolygon p;
  p.token = where.text(record, "token", rec);
  p.exterior = resolve_nodes(where, nodes, where.strings(record, "exterior_node_tokens", rec), rec);
  if (p.exterior.size() < 3) {
    where.fail(rec, "exterior has " + std::to_string(p.exterior.size()) + " nodes; a polygon needs at least 3");
  }
  const json& holes = where.field(record, "holes", rec);
  if (!holes.is_array()) where.fail(rec, "field 'holes' is not a list");
  for (std::size_t h = 0; h < holes.size(); ++h) {
    std::vector<Vec2> ring =
        resolve_nodes(where, nodes, where.strings(holes[h], "node_tokens", rec + " hole " + std::to_string(h)), rec);
    if (ring.empty()) continue;  // the devkit adds only non-empty holes
    if (ring.size() < 3) {
      where.fail(rec, "hole " + std::to_string(h) + " has " + std::to_string(ring.size()) +
                          " nodes; a ring needs at least 3");
    }
    p.holes.push_back(std::move(ring));
  }
  p.bounds = bounds_of(p.exterior);
  return p;
}

// The polygon and line layers, with token -> index for the layers that name them.
struct Geometry {
  std::vector<MapPolygon> polygons;
  std::vector<MapLine> lines;
  std::unordered_map<std::string, std::uint32_t> polygon_index, line_index;
};

Geometry read_geometry(const Where& where, const json& doc, const NodeTable& nodes) {
  Geometry g;
  const json& polygons = where.list_layer(doc, "polygon");
  for (std::size_t i = 0; i < polygons.size(); ++i) {
    MapPolygon p = read_polygon(where, nodes, polygons[i], record_name("polygon", polygons[i], i));
    g.polygon_index[p.token] = static_cast<std::uint32_t>(g.polygons.size());
    g.polygons.push_back(std::move(p));
  }
  const json& lines = where.list_layer(doc, "line");
  for (std::size_t i = 0; i < lines.size(); ++i) {
    const std::string rec = record_name("line", lines[i], i);
    MapLine l;
    l.token = where.text(lines[i], "token", rec);
    l.points = resolve_nodes(where, nodes, where.strings(lines[i], "node_tokens", rec), rec);
    l.bounds = bounds_of(l.points);
    g.line_index[l.token] = static_cast<std::uint32_t>(g.lines.size());
    g.lines.push_back(std::move(l));
  }
  return g;
}

// A record of a non-geometric layer: drivable_area names polygons, the other polygon
// layers one polygon, the line layers one line.
MapElement read_element(const Where& where, const json& record, const std::string& rec, MapLayer layer,
                        const Geometry& g) {
  MapElement e;
  e.token = where.text(record, "token", rec);
  e.bounds = Box::empty();
  const auto add_polygon = [&](const std::string& token) {
    const auto it = g.polygon_index.find(token);
    if (it == g.polygon_index.end()) where.fail(rec, "polygon " + token + " is not in 'polygon'");
    e.polygons.push_back(it->second);
    const Box& b = g.polygons[it->second].bounds;
    e.bounds.extend({b.x_min, b.y_min});
    e.bounds.extend({b.x_max, b.y_max});
  };
  if (layer == MapLayer::kDrivableArea) {
    for (const std::string& t : where.strings(record, "polygon_tokens", rec)) add_polygon(t);
  } else if (is_polygon_layer(layer)) {
    add_polygon(where.text(record, "polygon_token", rec));
  } else {
    const std::string t = where.text(record, "line_token", rec);
    const auto it = g.line_index.find(t);
    if (it == g.line_index.end()) where.fail(rec, "line " + t + " is not in 'line'");
    e.line = it->second;
    e.bounds = g.lines[it->second].bounds;
  }
  return e;
}

struct ElementLayer {
  std::vector<MapElement> elements;
  std::unordered_map<std::string, std::uint32_t> tokens;  // token -> index into elements
  GridIndex grid;
};

ElementLayer read_element_layer(const Where& where, const json& doc, MapLayer layer_id, const Geometry& g) {
  const std::string_view name = kLayerNames[static_cast<int>(layer_id)];
  const json& layer = where.list_layer(doc, name);
  ElementLayer out;
  std::vector<Box> boxes;
  for (std::size_t i = 0; i < layer.size(); ++i) {
    MapElement e = read_element(where, layer[i], record_name(name, layer[i], i), layer_id, g);
    out.tokens[e.token] = static_cast<std::uint32_t>(out.elements.size());
    boxes.push_back(e.bounds);
    out.elements.push_back(std::move(e));
  }
  out.grid = GridIndex(boxes, kCellSizeM);
  return out;
}

ArclinePath read_arcline_path(const Where& where, const json& p, const std::string& rec) {
  ArclinePath a;
  for (const auto& [key, pose] : {std::pair{"start_pose", &a.start_pose}, std::pair{"end_pose", &a.end_pose}}) {
    const json& v = where.field(p, key, rec);
    if (!v.is_array() || v.size() != 3) where.fail(rec, std::string("field '") + key + "' is not [x, y, yaw]");
    *pose = {{where.coordinate(v[0], rec, key), where.coordinate(v[1], rec, key)}, where.number(v[2], rec, key)};
  }
  a.shape = where.text(p, "shape", rec);
  if (a.shape.size() != 3 || a.shape.find_first_not_of("LRS") != std::string::npos) {
    where.fail(rec, "shape '" + a.shape + "' is not three of L, R, S");
  }
  a.radius_m = where.number(where.field(p, "radius", rec), rec, "radius");
  if (!(a.radius_m >= kMinRadiusM)) where.fail(rec, "radius " + shown(a.radius_m) + " is not >= 0.001 m");
  const json& lengths = where.field(p, "segment_length", rec);
  if (!lengths.is_array() || lengths.size() != 3) where.fail(rec, "field 'segment_length' is not 3 lengths");
  for (int k = 0; k < 3; ++k) {
    a.segment_length_m[k] = where.number(lengths[k], rec, "segment_length");
    if (a.segment_length_m[k] < 0.0) where.fail(rec, "segment_length is negative");
    if (a.segment_length_m[k] > kMaxSegmentLengthM) {
      where.fail(rec, "segment_length " + shown(a.segment_length_m[k]) + " is longer than 10 km");
    }
  }
  return a;
}

// {lane_token: [path, ...]}.
std::unordered_map<std::string, std::vector<ArclinePath>> read_arclines(const Where& where, const json& doc) {
  std::unordered_map<std::string, std::vector<ArclinePath>> out;
  const json& arclines = where.object_layer(doc, "arcline_path_3");
  for (auto it = arclines.begin(); it != arclines.end(); ++it) {
    const std::string lane = "arcline_path_3 " + it.key();
    if (!it.value().is_array()) where.fail(lane, "is not a list of paths");
    std::vector<ArclinePath> paths;
    for (std::size_t i = 0; i < it.value().size(); ++i) {
      paths.push_back(read_arcline_path(where, it.value()[i], lane + " path " + std::to_string(i)));
    }
    out[it.key()] = std::move(paths);
  }
  return out;
}

// {lane_token: {incoming: [...], outgoing: [...]}}.
std::unordered_map<std::string, LaneConnectivity> read_connectivity(const Where& where, const json& doc) {
  std::unordered_map<std::string, LaneConnectivity> out;
  const json& connectivity = where.object_layer(doc, "connectivity");
  for (auto it = connectivity.begin(); it != connectivity.end(); ++it) {
    const std::string rec = "connectivity " + it.key();
    out[it.key()] = {where.strings(it.value(), "incoming", rec), where.strings(it.value(), "outgoing", rec)};
  }
  return out;
}

}  // namespace

std::string_view map_layer_name(MapLayer layer) { return kLayerNames[static_cast<int>(layer)]; }

std::optional<MapLayer> parse_map_layer(std::string_view name) {
  for (int i = 0; i < kMapLayerCount; ++i) {
    if (kLayerNames[i] == name) return static_cast<MapLayer>(i);
  }
  return std::nullopt;
}

bool is_polygon_layer(MapLayer layer) { return static_cast<int>(layer) <= static_cast<int>(MapLayer::kLaneConnector); }

bool polygon_intersects_box(const MapPolygon& polygon, const Box& box) {
  if (polygon.exterior.empty() || !polygon.bounds.overlaps(box)) return false;
  if (ring_touches_box(polygon.exterior, box)) return true;
  for (const auto& hole : polygon.holes) {
    if (ring_touches_box(hole, box)) return true;
  }
  // No boundary meets the box: it lies wholly inside the area, outside it, or in a hole.
  const Vec2 corner{box.x_min, box.y_min};
  if (!ring_contains(polygon.exterior, corner)) return false;
  for (const auto& hole : polygon.holes) {
    if (ring_contains(hole, corner)) return false;
  }
  return true;
}

MapExpansion MapExpansion::load(const fs::path& dataroot, const std::string& map_name) {
  // The name comes from log.json's location: it must not leave maps/expansion/.
  const std::string stem = safe_file_stem(map_name, "map name", (dataroot / "maps" / "expansion").string());
  return load(dataroot / "maps" / "expansion" / (stem + ".json"));
}

MapExpansion MapExpansion::load(const fs::path& json_path) {
  const std::string file = json_path.string();
  const Where where(file);
  const json doc = parse_map_document(json_path);
  if (!doc.is_object()) throw InputError(located(file, "expected a map expansion object"));
  MapExpansion m;
  m.name_ = json_path.stem().string();
  m.version_ = doc.contains("version") && doc["version"].is_string() ? doc["version"].get<std::string>() : "1.0";
  if (m.version_ < "1.3") {
    throw InputError(located(file, "map version " + m.version_ + " is outdated: v1.3 or later is required"));
  }
  if (const auto it = doc.find("canvas_edge"); it != doc.end() && it->is_array() && it->size() == 2) {
    m.canvas_edge_m_ = {where.coordinate((*it)[0], "canvas_edge", "x"), where.coordinate((*it)[1], "canvas_edge", "y")};
  }
  // Layers are read in the devkit's order, each resolving its tokens against those
  // before it: node, then polygon and line, then the non-geometric layers.
  const NodeTable nodes = read_nodes(where, doc);
  Geometry geometry = read_geometry(where, doc, nodes);
  for (int li = 0; li < kMapLayerCount; ++li) {
    ElementLayer layer = read_element_layer(where, doc, static_cast<MapLayer>(li), geometry);
    m.layers_[li] = std::move(layer.elements);
    m.layer_tokens_[li] = std::move(layer.tokens);
    m.grids_[li] = std::move(layer.grid);
  }
  m.polygons_ = std::move(geometry.polygons);
  m.lines_ = std::move(geometry.lines);
  m.arclines_ = read_arclines(where, doc);
  m.connectivity_ = read_connectivity(where, doc);
  return m;
}

const std::vector<MapElement>& MapExpansion::elements(MapLayer layer) const {
  return layers_[static_cast<int>(layer)];
}

std::optional<std::uint32_t> MapExpansion::find(MapLayer layer, const std::string& token) const {
  const auto& index = layer_tokens_[static_cast<int>(layer)];
  const auto it = index.find(token);
  if (it == index.end()) return std::nullopt;
  return it->second;
}

std::vector<std::uint32_t> MapExpansion::records_in_box(MapLayer layer, const Box& box,
                                                        QueryMode mode) const {
  const int li = static_cast<int>(layer);
  std::vector<std::uint32_t> found = grids_[li].query(box);
  if (mode == QueryMode::kBoundsOverlap) return found;
  std::vector<std::uint32_t> out;
  for (std::uint32_t i : found) {
    const MapElement& e = layers_[li][i];
    bool hit = false;
    if (is_polygon_layer(layer)) {
      for (std::uint32_t p : e.polygons) hit = hit || polygon_intersects_box(polygons_[p], box);
    } else {
      // The devkit's _is_line_record_in_patch: some node strictly inside the box.
      for (Vec2 v : lines_[e.line].points) {
        hit = hit || (v.x > box.x_min && v.x < box.x_max && v.y > box.y_min && v.y < box.y_max);
      }
    }
    if (hit) out.push_back(i);
  }
  return out;
}

const std::vector<ArclinePath>* MapExpansion::arcline_paths(const std::string& lane_token) const {
  const auto it = arclines_.find(lane_token);
  return it == arclines_.end() ? nullptr : &it->second;
}

std::vector<geometry::Pose2> MapExpansion::lane_centerline(const std::string& lane_token,
                                                           double resolution_m) const {
  const auto* paths = arcline_paths(lane_token);
  return paths ? discretize_lane(*paths, resolution_m) : std::vector<geometry::Pose2>{};
}

const LaneConnectivity* MapExpansion::connectivity(const std::string& lane_token) const {
  const auto it = connectivity_.find(lane_token);
  return it == connectivity_.end() ? nullptr : &it->second;
}

std::vector<LaneCenterline> MapExpansion::lanes_in_box(const Box& box, double resolution_m) const {
  std::vector<LaneCenterline> out;
  for (MapLayer layer : {MapLayer::kLane, MapLayer::kLaneConnector}) {
    for (std::uint32_t i : records_in_box(layer, box)) {
      const std::string& token = elements(layer)[i].token;
      out.push_back({token, layer == MapLayer::kLaneConnector, lane_centerline(token, resolution_m)});
    }
  }
  return out;
}

}  // namespace covernet::data::nuscenes
