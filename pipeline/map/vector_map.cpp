#include "map/vector_map.h"

#include <nlohmann/json.hpp>
#include <spdlog/spdlog.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <set>

#include "core/error.h"
#include "core/files.h"
#include "core/limits.h"

namespace tbv {

namespace {

using nlohmann::json;

// Reads the fields of one entity ("lane 1234", "pedestrian crossing 55", ...), so every error
// names the file and the entity.
class EntityReader {
 public:
  EntityReader(const json& object, const std::string& where, std::string entity)
      : object_(object), where_(where), entity_(std::move(entity)) {}

  const json& field(const char* key) const {
    const auto it = object_.find(key);
    if (it == object_.end()) fail(where_, "{}: missing key '{}'", entity_, key);
    return *it;
  }
  bool boolean(const char* key) const {
    const json& value = field(key);
    if (!value.is_boolean()) fail(where_, "{}: '{}' must be a boolean", entity_, key);
    return value.get<bool>();
  }
  std::string string(const char* key) const {
    const json& value = field(key);
    if (!value.is_string()) fail(where_, "{}: '{}' must be a string", entity_, key);
    return value.get<std::string>();
  }
  std::int64_t integer(const json& value, const std::string& what) const {
    if (value.is_number_unsigned()) {
      const auto u = value.get<std::uint64_t>();
      if (u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
        fail(where_, "{}: {} {} does not fit a 64-bit id", entity_, what, u);
      return static_cast<std::int64_t>(u);
    }
    if (!value.is_number_integer()) fail(where_, "{}: {} must be an integer", entity_, what);
    return value.get<std::int64_t>();
  }
  std::int64_t integer(const char* key) const { return integer(field(key), fmt::format("'{}'", key)); }
  std::optional<std::int64_t> optional_integer(const char* key) const {
    const json& value = field(key);
    if (value.is_null()) return std::nullopt;
    return integer(value, fmt::format("'{}'", key));
  }
  std::vector<std::int64_t> integer_list(const char* key) const {
    const json& value = field(key);
    if (!value.is_array()) fail(where_, "{}: '{}' must be an array of ids", entity_, key);
    std::vector<std::int64_t> ids;
    ids.reserve(value.size());
    for (const json& item : value) ids.push_back(integer(item, fmt::format("an entry of '{}'", key)));
    return ids;
  }
  double coordinate(const json& point, const char* axis, const char* key) const {
    const auto it = point.find(axis);
    if (it == point.end()) fail(where_, "{}: a point of '{}' lacks '{}'", entity_, key, axis);
    if (!it->is_number()) fail(where_, "{}: '{}' of a point of '{}' must be a number", entity_, axis, key);
    const double v = it->get<double>();
    if (!std::isfinite(v)) fail(where_, "{}: a point of '{}' has a non-finite {}", entity_, key, axis);
    if (std::abs(v) > kMaxCityCoordinateM)
      fail(where_,
           "{}: a point of '{}' has {} = {}, not plausible (more than {:.0f} km from the city origin)",
           entity_, key, axis, v, kMaxCityCoordinateM / 1000.0);
    return v;
  }
  Polyline3 points(const char* key) const {
    const json& value = field(key);
    if (!value.is_array()) fail(where_, "{}: '{}' must be an array of points", entity_, key);
    Polyline3 out;
    out.reserve(value.size());
    for (const json& point : value) {
      if (!point.is_object())
        fail(where_, "{}: '{}' holds a point that is not an {{x, y, z}} object", entity_, key);
      out.emplace_back(coordinate(point, "x", key), coordinate(point, "y", key), coordinate(point, "z", key));
    }
    return out;
  }
  const std::string& entity() const { return entity_; }

 private:
  const json& object_;
  const std::string& where_;
  std::string entity_;
};

// The id of an entity, checked against its key (keys are decimal strings of the integer id).
std::int64_t entity_id(const std::string& key, const json& object, const std::string& where,
                       const char* kind) {
  if (!object.is_object()) fail(where, "{} '{}': not a JSON object", kind, key);
  const EntityReader reader(object, where, fmt::format("{} '{}'", kind, key));
  const std::int64_t id = reader.integer("id");
  if (std::to_string(id) != key) fail(where, "{} '{}': id {} does not match its key", kind, key, id);
  return id;
}

LaneSegment parse_lane(const std::string& key, const json& object, const std::string& where) {
  LaneSegment lane;
  lane.id = entity_id(key, object, where, "lane");
  const EntityReader r(object, where, fmt::format("lane {}", lane.id));
  lane.is_intersection = r.boolean("is_intersection");
  const std::string lane_type = r.string("lane_type");
  const auto parsed_type = parse_lane_type(lane_type);
  if (!parsed_type) fail(where, "lane {}: unknown lane_type '{}'", lane.id, lane_type);
  lane.lane_type = *parsed_type;
  lane.left_boundary = r.points("left_lane_boundary");
  lane.right_boundary = r.points("right_lane_boundary");
  for (const auto* side : {"left_lane_boundary", "right_lane_boundary"}) {
    const auto& boundary =
        std::string(side) == "left_lane_boundary" ? lane.left_boundary : lane.right_boundary;
    if (boundary.size() < 2)
      fail(where, "lane {}: {} has {} point(s) (at least 2 needed)", lane.id, side, boundary.size());
  }
  for (const auto* side : {"left_lane_mark_type", "right_lane_mark_type"}) {
    const std::string text = r.string(side);
    const auto mark = parse_lane_mark_type(text);
    if (!mark) fail(where, "lane {}: unknown {} '{}'", lane.id, side, text);
    (std::string(side) == "left_lane_mark_type" ? lane.left_mark : lane.right_mark) = *mark;
  }
  lane.successors = r.integer_list("successors");
  lane.predecessors = r.integer_list("predecessors");
  lane.left_neighbor = r.optional_integer("left_neighbor_id");
  lane.right_neighbor = r.optional_integer("right_neighbor_id");
  return lane;
}

std::array<Eigen::Vector3d, 2> parse_edge(const EntityReader& r, const char* key, std::int64_t id,
                                          const std::string& where) {
  const Polyline3 points = r.points(key);
  if (points.size() != 2)
    fail(where, "pedestrian crossing {}: {} has {} point(s) (expected 2)", id, key, points.size());
  return {points[0], points[1]};
}

PedestrianCrossing parse_crossing(const std::string& key, const json& object, const std::string& where) {
  PedestrianCrossing crossing;
  crossing.id = entity_id(key, object, where, "pedestrian crossing");
  const EntityReader r(object, where, fmt::format("pedestrian crossing {}", crossing.id));
  crossing.edge1 = parse_edge(r, "edge1", crossing.id, where);
  crossing.edge2 = parse_edge(r, "edge2", crossing.id, where);
  return crossing;
}

DrivableArea parse_area(const std::string& key, const json& object, const std::string& where) {
  DrivableArea area;
  area.id = entity_id(key, object, where, "drivable area");
  const EntityReader r(object, where, fmt::format("drivable area {}", area.id));
  area.boundary = r.points("area_boundary");
  if (area.boundary.size() < 3)
    fail(where, "drivable area {}: area_boundary has {} point(s) (at least 3 needed)", area.id,
         area.boundary.size());
  return area;
}

// Parses every entity of one top-level collection, returned sorted by id.
template <typename Entity, typename ParseOne>
std::vector<Entity> parse_collection(const json& root, const char* key, const std::string& where,
                                     ParseOne parse_one) {
  const json& collection = root.at(key);
  if (!collection.is_object()) fail(where, "'{}' must be an object keyed by id", key);
  std::vector<Entity> entities;
  entities.reserve(collection.size());
  for (const auto& [entity_key, object] : collection.items())
    entities.push_back(parse_one(entity_key, object, where));
  std::sort(entities.begin(), entities.end(), [](const Entity& a, const Entity& b) { return a.id < b.id; });
  return entities;
}

// --- Serialisation in Python json.dumps layout ---

void append_number(std::string& out, double v) {
  if (!std::isfinite(v)) throw Error("VectorMap::to_json_text", "a coordinate is not finite");
  const std::string text = fmt::format("{}", v);  // shortest text that reads back exactly
  out += text;
  // Python writes floats with a fraction or exponent; keep the file's "float" look.
  if (text.find_first_of(".eE") == std::string::npos) out += ".0";
}

void append_points(std::string& out, const Eigen::Vector3d* begin, const Eigen::Vector3d* end) {
  out += '[';
  for (const Eigen::Vector3d* p = begin; p != end; ++p) {
    if (p != begin) out += ", ";
    out += "{\"x\": ";
    append_number(out, p->x());
    out += ", \"y\": ";
    append_number(out, p->y());
    out += ", \"z\": ";
    append_number(out, p->z());
    out += '}';
  }
  out += ']';
}

void append_points(std::string& out, const Polyline3& points) {
  append_points(out, points.data(), points.data() + points.size());
}

void append_ids(std::string& out, const std::vector<std::int64_t>& ids) {
  out += '[';
  for (std::size_t i = 0; i < ids.size(); ++i) {
    if (i > 0) out += ", ";
    out += std::to_string(ids[i]);
  }
  out += ']';
}

void append_optional_id(std::string& out, const std::optional<std::int64_t>& id) {
  out += id ? std::to_string(*id) : "null";
}

void append_lane(std::string& out, const LaneSegment& lane) {
  out += fmt::format("\"{0}\": {{\"id\": {0}, \"is_intersection\": {1}, \"lane_type\": \"{2}\", ", lane.id,
                     lane.is_intersection ? "true" : "false", to_string(lane.lane_type));
  out += "\"left_lane_boundary\": ";
  append_points(out, lane.left_boundary);
  out +=
      fmt::format(", \"left_lane_mark_type\": \"{}\", \"right_lane_boundary\": ", to_string(lane.left_mark));
  append_points(out, lane.right_boundary);
  out += fmt::format(", \"right_lane_mark_type\": \"{}\", \"successors\": ", to_string(lane.right_mark));
  append_ids(out, lane.successors);
  out += ", \"predecessors\": ";
  append_ids(out, lane.predecessors);
  out += ", \"right_neighbor_id\": ";
  append_optional_id(out, lane.right_neighbor);
  out += ", \"left_neighbor_id\": ";
  append_optional_id(out, lane.left_neighbor);
  out += '}';
}

void append_crossing(std::string& out, const PedestrianCrossing& crossing) {
  out += fmt::format("\"{}\": {{\"edge1\": ", crossing.id);
  append_points(out, crossing.edge1.data(), crossing.edge1.data() + 2);
  out += ", \"edge2\": ";
  append_points(out, crossing.edge2.data(), crossing.edge2.data() + 2);
  out += fmt::format(", \"id\": {}}}", crossing.id);
}

void append_area(std::string& out, const DrivableArea& area) {
  out += fmt::format("\"{}\": {{\"area_boundary\": ", area.id);
  append_points(out, area.boundary);
  out += fmt::format(", \"id\": {}}}", area.id);
}

template <typename Entity, typename AppendOne>
void append_collection(std::string& out, const char* key, const std::vector<Entity>& entities,
                       AppendOne append_one) {
  out += fmt::format("\"{}\": {{", key);
  for (std::size_t i = 0; i < entities.size(); ++i) {
    if (i > 0) out += ", ";
    append_one(out, entities[i]);
  }
  out += '}';
}

Polyline3 pivot_centerline(const Eigen::Vector3d& pivot, const Polyline3& arc) {
  Polyline3 out;
  out.reserve(arc.size());
  for (const auto& p : arc) out.push_back(0.5 * (p + pivot));
  return out;
}

}  // namespace

Polyline2 LaneSegment::polygon() const {
  Polyline2 ring;
  ring.reserve(right_boundary.size() + left_boundary.size() + 1);
  for (const auto& p : right_boundary) ring.emplace_back(p.x(), p.y());
  for (auto it = left_boundary.rbegin(); it != left_boundary.rend(); ++it)
    ring.emplace_back(it->x(), it->y());
  if (!right_boundary.empty()) ring.push_back(ring.front());
  return ring;
}

Polyline3 LaneSegment::centerline(int n) const {
  if (left_boundary.empty() || right_boundary.empty()) return {};
  if (left_boundary.size() == 1) return pivot_centerline(left_boundary.front(), right_boundary);
  if (right_boundary.size() == 1) return pivot_centerline(right_boundary.front(), left_boundary);
  const Polyline3 left = resample_by_arc_length(left_boundary, n);
  const Polyline3 right = resample_by_arc_length(right_boundary, n);
  Polyline3 out(left.size());
  for (std::size_t i = 0; i < left.size(); ++i) out[i] = 0.5 * (left[i] + right[i]);
  return out;
}

Polyline2 LaneSegment::centerline_xy(int n) const {
  if (left_boundary.size() < 2 || right_boundary.size() < 2) return to_xy(centerline(n));
  const Polyline2 left = resample_by_arc_length(to_xy(left_boundary), n);
  const Polyline2 right = resample_by_arc_length(to_xy(right_boundary), n);
  Polyline2 out(left.size());
  for (std::size_t i = 0; i < left.size(); ++i) out[i] = 0.5 * (left[i] + right[i]);
  return out;
}

bool LaneSegment::operator==(const LaneSegment& o) const {
  return id == o.id && is_intersection == o.is_intersection && lane_type == o.lane_type &&
         left_boundary == o.left_boundary && right_boundary == o.right_boundary && left_mark == o.left_mark &&
         right_mark == o.right_mark && successors == o.successors && predecessors == o.predecessors &&
         left_neighbor == o.left_neighbor && right_neighbor == o.right_neighbor;
}

Polyline2 PedestrianCrossing::polygon() const {
  return {edge1[0].head<2>(), edge1[1].head<2>(), edge2[1].head<2>(), edge2[0].head<2>()};
}

bool PedestrianCrossing::operator==(const PedestrianCrossing& o) const {
  return id == o.id && edge1 == o.edge1 && edge2 == o.edge2;
}

Polyline2 DrivableArea::polygon() const {
  return to_xy(boundary);
}

bool DrivableArea::operator==(const DrivableArea& o) const {
  return id == o.id && boundary == o.boundary;
}

EntityOrder parse_entity_order(const std::string& name, const std::string& where) {
  if (name == "id") return EntityOrder::id;
  if (name == "file") return EntityOrder::file;
  fail(where, "key 'rasterize.entity_order' must be id or file (got '{}')", name);
}

std::string_view to_string(EntityOrder order) {
  return order == EntityOrder::id ? "id" : "file";
}

namespace {

/// Puts a collection parsed in id order into the order of its keys in the text.
template <typename Entity>
void to_file_order(std::vector<Entity>& entities, const nlohmann::ordered_json& root, const char* key) {
  if (!root.contains(key) || !root.at(key).is_object()) return;
  std::map<std::string, std::size_t> rank;
  for (const auto& [entity_key, object] : root.at(key).items()) rank.emplace(entity_key, rank.size());
  std::stable_sort(entities.begin(), entities.end(), [&](const Entity& a, const Entity& b) {
    return rank.at(std::to_string(a.id)) < rank.at(std::to_string(b.id));
  });
}

}  // namespace

VectorMap VectorMap::load_file(const std::filesystem::path& path, EntityOrder order) {
  return parse(read_file(path), path.string(), order);
}

VectorMap VectorMap::parse(const std::string& json_text, const std::string& where, EntityOrder order) {
  json root;
  try {
    root = json::parse(json_text);
  } catch (const json::exception& e) {
    fail(where, "malformed JSON: {}", e.what());
  }
  if (!root.is_object()) fail(where, "the vector map must be a JSON object");
  for (const char* key : {"lane_segments", "drivable_areas"})
    if (!root.contains(key)) fail(where, "missing top-level key '{}'", key);

  VectorMap map;
  try {
    map.lane_segments = parse_collection<LaneSegment>(root, "lane_segments", where, parse_lane);
    map.drivable_areas = parse_collection<DrivableArea>(root, "drivable_areas", where, parse_area);
    if (root.contains("pedestrian_crossings"))
      map.pedestrian_crossings =
          parse_collection<PedestrianCrossing>(root, "pedestrian_crossings", where, parse_crossing);
    else
      spdlog::warn("{}: no 'pedestrian_crossings' in the vector map; using none", where);
  } catch (const json::exception& e) {
    // Every type is checked before access, so this is a defect guard, not an expected path.
    fail(where, "unexpected JSON structure: {}", e.what());
  }
  if (order == EntityOrder::file) {
    // A second, order-keeping parse for the key order only (the text parsed above already).
    const auto ordered = nlohmann::ordered_json::parse(json_text);
    to_file_order(map.lane_segments, ordered, "lane_segments");
    to_file_order(map.drivable_areas, ordered, "drivable_areas");
    to_file_order(map.pedestrian_crossings, ordered, "pedestrian_crossings");
  }
  map.reindex();
  map.rebuild_predecessors();
  return map;
}

std::string VectorMap::to_json_text() const {
  std::string out = "{";
  append_collection(out, "lane_segments", lane_segments, append_lane);
  out += ", ";
  append_collection(out, "pedestrian_crossings", pedestrian_crossings, append_crossing);
  out += ", ";
  append_collection(out, "drivable_areas", drivable_areas, append_area);
  out += '}';
  return out;
}

const LaneSegment* VectorMap::find_lane(std::int64_t id) const {
  const auto it = lane_index_.find(id);
  if (it != lane_index_.end() && it->second < lane_segments.size() && lane_segments[it->second].id == id)
    return &lane_segments[it->second];
  // A fresh index answers misses on its own; a stale one (lanes edited without reindex) falls
  // back to a scan so a lookup is never wrong.
  const bool index_fresh = lane_index_.size() == lane_segments.size() && it == lane_index_.end();
  if (index_fresh) return nullptr;
  for (const auto& lane : lane_segments)
    if (lane.id == id) return &lane;
  return nullptr;
}

void VectorMap::reindex() {
  lane_index_.clear();
  for (std::size_t i = 0; i < lane_segments.size(); ++i)
    if (!lane_index_.emplace(lane_segments[i].id, i).second)
      fail("vector map", "duplicate lane id {}", lane_segments[i].id);
}

void VectorMap::rebuild_predecessors() {
  std::map<std::int64_t, std::set<std::int64_t>> reversed;
  for (const auto& lane : lane_segments)
    for (std::int64_t successor : lane.successors) reversed[successor].insert(lane.id);
  for (auto& lane : lane_segments) {
    std::set<std::int64_t> merged(lane.predecessors.begin(), lane.predecessors.end());
    if (const auto it = reversed.find(lane.id); it != reversed.end())
      merged.insert(it->second.begin(), it->second.end());
    lane.predecessors.assign(merged.begin(), merged.end());
  }
}

bool VectorMap::operator==(const VectorMap& other) const {
  return lane_segments == other.lane_segments && pedestrian_crossings == other.pedestrian_crossings &&
         drivable_areas == other.drivable_areas;
}

}  // namespace tbv
