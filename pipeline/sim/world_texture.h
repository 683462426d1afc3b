#pragma once
// The world's ground appearance, evaluated analytically at any city (x, y): asphalt with value
// noise inside the drivable area, a kerb band, a concrete sidewalk, grass beyond; white/yellow
// paint strokes (lane lines, dashed 3 m on / 9 m off) and filled convex paint polygons
// (crosswalk bars, stop lines). Edges are anti-aliased by analytic box-filter coverage over a
// footprint given by the caller (footprint 0 = exact, hard-edged truth).
//
// A WorldTexture is fully described by its JSON (to_json / from_json, stored in the truth
// folder), so tbv-accuracy can rebuild it and resample the truth on any canvas.
#include <Eigen/Core>
#include <nlohmann/json_fwd.hpp>

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "geometry/polyline.h"
#include "map/vector_map.h"
#include "sim/sim_types.h"

namespace tbv::sim {

struct TextureParams {
  std::uint64_t seed = 0;  // value-noise lattice seed
  Rgb asphalt{82, 82, 86};
  Rgb kerb{188, 186, 180};
  Rgb sidewalk{168, 165, 158};
  Rgb grass{76, 108, 54};
  Rgb white_paint{236, 236, 230};
  Rgb yellow_paint{228, 184, 42};
  Rgb blue_paint{40, 80, 196};
  double kerb_width_m = 0.15;          // band just outside the drivable area
  double sidewalk_width_m = 3.0;       // kerb + concrete, measured from the drivable edge
  double line_width_m = 0.15;          // single lane lines
  double double_line_width_m = 0.12;   // each line of a double mark
  double double_line_offset_m = 0.15;  // centre of each double line from the boundary
  double dash_on_m = 3.0;              // world dash rhythm (the pipeline's map draws 1 m/1 m)
  double dash_off_m = 9.0;
  double stop_line_width_m = 0.45;  // centred on the intersection-lane entry
  double crosswalk_bar_m = 0.5;     // bar width along the walking axis
  double crosswalk_period_m = 1.0;  // bar + gap
  double crosswalk_inset_m = 0.15;  // bars stop this far inside the crossing's edges
  double noise_amplitude = 7.0;     // grey levels, asphalt (0.6 m cells) + 0.5x fine grain
};

void to_json(nlohmann::json& j, const TextureParams& p);
void from_json(const nlohmann::json& j, TextureParams& p);

/// A painted line: constant width along a polyline, solid or dashed (phase starts with paint at
/// the polyline's first vertex).
struct PaintStroke {
  Polyline2 line;
  double half_width_m = 0.075;
  Rgb color{236, 236, 230};
  bool dashed = false;
  std::string source;  // "lane:<id>:left|right[:a|b]" for the truth and for world edits
};

/// A filled convex paint polygon (crosswalk bar, stop line).
struct PaintPolygon {
  Polyline2 ring;  // convex, open, either orientation
  Rgb color{236, 236, 230};
  std::string source;  // "crosswalk:<id>", "stop_line:<lane id>"
};

struct PaintSet {
  std::vector<PaintStroke> strokes;
  std::vector<PaintPolygon> polygons;
};

/// The paint a real road with this map would carry: every painted lane boundary once
/// (boundaries shared by two lanes are deduplicated by their endpoints), crosswalk bars from the
/// pedestrian crossings and stop lines at the entry of every intersection lane.
PaintSet paint_from_map(const VectorMap& map, const TextureParams& params);
/// Bars of a zebra crossing given by its two edges (along the walking axis).
std::vector<PaintPolygon> crosswalk_bars(const Eigen::Vector2d& e1a, const Eigen::Vector2d& e1b,
                                         const Eigen::Vector2d& e2a, const Eigen::Vector2d& e2b,
                                         const TextureParams& params, const std::string& source);

class WorldTexture {
 public:
  WorldTexture(TextureParams params, std::vector<Polyline2> drivable_areas, PaintSet paint);

  nlohmann::json to_json() const;
  static WorldTexture from_json(const nlohmann::json& j);

  /// Colour at city (x, y), box-filtered over a square footprint of `footprint_m` (0 = exact).
  Rgb color_at(double x, double y, double footprint_m = 0.0) const;
  /// Paint coverage 0..1 at (x, y) (any colour), same filter.
  double paint_coverage(double x, double y, double footprint_m = 0.0) const;
  /// Signed distance to the drivable area's outer boundary: < 0 inside, > 0 outside; clamped
  /// to +-limit (at most kZoneRadius); a smaller limit is faster.
  double drivable_signed_distance(double x, double y, double limit = kZoneRadius) const;
  bool is_drivable(double x, double y) const { return drivable_signed_distance(x, y) < 0; }

  const TextureParams& params() const { return p_; }
  const PaintSet& paint() const { return paint_; }
  const std::vector<Polyline2>& drivable_areas() const { return drivable_; }

  static constexpr double kZoneRadius = 7.0;  // |signed distance| is exact up to this

 private:
  struct EdgeRef {
    std::uint32_t polygon;
    std::uint32_t vertex;
  };  // edge vertex -> vertex+1
  struct ZoneCell {
    bool centre_inside_union = false;
    std::vector<std::uint32_t> polygons;                   // polygons with an edge near the cell
    std::vector<std::uint8_t> centre_inside;               // per entry of `polygons`
    std::vector<EdgeRef> parity_edges;                     // edges within the cell's half-diagonal
    std::vector<std::array<Eigen::Vector2d, 2>> exterior;  // outer-boundary pieces within reach,
    std::vector<double> exterior_lb;  // sorted by their distance to the cell centre (this list)
  };
  struct PaintRef {
    std::uint32_t primitive;
    std::uint32_t segment;
    bool polygon;
  };
  void build_zone_index();
  void build_paint_index();
  Rgb ground_color(double x, double y, double footprint) const;
  /// Composites paint over `base`; returns the total coverage.
  double composite_paint(double x, double y, double footprint, Rgb* color) const;

  TextureParams p_;
  std::vector<Polyline2> drivable_;
  PaintSet paint_;
  std::vector<std::vector<double>> stroke_arclength_;
  // Zone grid
  double zx0_ = 0, zy0_ = 0, zcell_ = 2.0;
  int zcols_ = 0, zrows_ = 0;
  std::vector<ZoneCell> zone_;
  // Paint grid
  double px0_ = 0, py0_ = 0, pcell_ = 4.0;
  int pcols_ = 0, prows_ = 0;
  std::vector<std::vector<PaintRef>> paint_cells_;
};

}  // namespace tbv::sim
