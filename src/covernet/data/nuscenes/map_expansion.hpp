#pragma once
// The nuScenes map expansion (DIR/maps/expansion/<map>.json, schema v1.3), read with the
// devkit's semantics (nuscenes/map_expansion/map_api.py), with a grid index per layer so
// that "every record of this layer in this box" costs O(elements in view).
//
// Geometry is resolved at load: a polygon holds its exterior ring and its non-empty
// holes as global (x, y) metres, a line its points. A malformed polygon (fewer than 3
// exterior nodes, a hole of 1 or 2 nodes, a node token that is not in 'node', a
// non-finite coordinate) or a record naming an unknown polygon/line is an InputError
// "<file>: <layer> <token>: <what>".

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "covernet/data/nuscenes/arcline.hpp"
#include "covernet/data/nuscenes/spatial_index.hpp"
#include "covernet/geometry/pose2.hpp"

namespace covernet::data::nuscenes {

// The devkit's non-geometric layers: polygon layers first, then line layers.
enum class MapLayer {
  kDrivableArea, kRoadSegment, kRoadBlock, kLane, kPedCrossing, kWalkway, kStopLine,
  kCarparkArea, kLaneConnector,               // polygons
  kRoadDivider, kLaneDivider, kTrafficLight,  // lines
};
inline constexpr int kMapLayerCount = 12;

std::string_view map_layer_name(MapLayer layer);          // "drivable_area", ...
std::optional<MapLayer> parse_map_layer(std::string_view name);
bool is_polygon_layer(MapLayer layer);

struct MapPolygon {
  std::string token;
  std::vector<geometry::Vec2> exterior;             // not closed (first != last)
  std::vector<std::vector<geometry::Vec2>> holes;   // non-empty holes only, as the devkit
  Box bounds;                                       // of the exterior
};

struct MapLine {
  std::string token;
  std::vector<geometry::Vec2> points;
  Box bounds;  // empty for a line of no nodes (a few exist in Queenstown)
};

// A record of a non-geometric layer: its polygons (drivable_area may have several,
// other polygon layers exactly one) or its line.
struct MapElement {
  std::string token;
  std::vector<std::uint32_t> polygons;  // indices into MapExpansion::polygons()
  std::uint32_t line = 0xFFFFFFFFu;     // index into MapExpansion::lines(), line layers
  Box bounds;
};

struct LaneConnectivity {
  std::vector<std::string> incoming, outgoing;
};

// A lane or lane connector's centerline, discretized as the devkit's discretize_lanes.
struct LaneCenterline {
  std::string token;
  bool is_connector = false;
  std::vector<geometry::Pose2> poses;  // global x, y (m) and heading (rad)
};

enum class QueryMode {
  kIntersects,    // the devkit's get_records_in_patch(mode='intersect'): polygons that
                  // intersect the (closed) box; lines with a node strictly inside it
  kBoundsOverlap  // records whose bounding box overlaps the box (a superset; cheaper)
};

class MapExpansion {
 public:
  // Reads one expansion file. `map_name` names it in the result (the file's stem).
  static MapExpansion load(const std::filesystem::path& json_path);
  // DIR/maps/expansion/<map_name>.json.
  static MapExpansion load(const std::filesystem::path& dataroot, const std::string& map_name);

  const std::string& name() const { return name_; }
  const std::string& version() const { return version_; }
  std::pair<double, double> canvas_edge_m() const { return canvas_edge_m_; }

  const std::vector<MapPolygon>& polygons() const { return polygons_; }
  const std::vector<MapLine>& lines() const { return lines_; }
  const std::vector<MapElement>& elements(MapLayer layer) const;
  std::optional<std::uint32_t> find(MapLayer layer, const std::string& token) const;

  // Indices into elements(layer) of the records in `box`, ascending.
  std::vector<std::uint32_t> records_in_box(MapLayer layer, const Box& box,
                                            QueryMode mode = QueryMode::kIntersects) const;

  // Lanes and lane connectors intersecting `box` (the devkit's get_lanes_in_radius with
  // box = centre +- radius), lanes first, each discretized at `resolution_m`.
  std::vector<LaneCenterline> lanes_in_box(const Box& box, double resolution_m) const;

  // A lane's arcline paths; nullptr when it has none (the devkit then discretizes to
  // nothing in discretize_lanes).
  const std::vector<ArclinePath>* arcline_paths(const std::string& lane_token) const;
  std::vector<geometry::Pose2> lane_centerline(const std::string& lane_token,
                                               double resolution_m) const;
  const LaneConnectivity* connectivity(const std::string& lane_token) const;

 private:
  std::string name_, version_;
  std::pair<double, double> canvas_edge_m_{0.0, 0.0};
  std::vector<MapPolygon> polygons_;
  std::vector<MapLine> lines_;
  std::vector<MapElement> layers_[kMapLayerCount];
  std::unordered_map<std::string, std::uint32_t> layer_tokens_[kMapLayerCount];
  GridIndex grids_[kMapLayerCount];
  std::unordered_map<std::string, std::vector<ArclinePath>> arclines_;
  std::unordered_map<std::string, LaneConnectivity> connectivity_;
};

// Shapely's polygon.intersects(box) for a polygon with holes and a closed box:
// boundaries touching count.
bool polygon_intersects_box(const MapPolygon& polygon, const Box& box);

}  // namespace covernet::data::nuscenes
