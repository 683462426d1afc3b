#include "render/bev_draw.h"

#include <opencv2/imgproc.hpp>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <vector>

#include "core/error.h"

namespace tbv {
namespace {

// Extra pixels kept around the canvas when clipping, so that clip edges, caps and the
// one-pixel anti-aliasing fringe all fall outside the visible image.
constexpr double kClipMarginPx = 4.0;

struct PixelBox {
  double lo = 0.0;
  double hi = 0.0;
  bool contains(const Eigen::Vector2d& p) const {
    return p.x() >= lo && p.x() <= hi && p.y() >= lo && p.y() <= hi;
  }
};

PixelBox clip_box(const BevCanvas& canvas, double margin) {
  return {-margin, canvas.size_px() - 1.0 + margin};
}

cv::Scalar scalar_of(Rgb colour) {
  return cv::Scalar(colour.r, colour.g, colour.b);
}

// Pixel coordinates of every vertex; false if any is not finite.
bool to_pixels(const BevCanvas& canvas, const Polyline2& city, Polyline2& pixels) {
  pixels.clear();
  pixels.reserve(city.size());
  for (const auto& p : city) {
    if (!p.allFinite()) return false;
    pixels.push_back(canvas.city_to_pixel(p));
  }
  return true;
}

struct Bounds {
  double min_x, max_x, min_y, max_y;
};

Bounds bounds_of(const Polyline2& pixels) {
  Bounds b{pixels.front().x(), pixels.front().x(), pixels.front().y(), pixels.front().y()};
  for (const auto& p : pixels) {
    b.min_x = std::min(b.min_x, p.x());
    b.max_x = std::max(b.max_x, p.x());
    b.min_y = std::min(b.min_y, p.y());
    b.max_y = std::max(b.max_y, p.y());
  }
  return b;
}

// True if the bounding box misses `box` entirely.
bool bbox_misses(const Bounds& b, const PixelBox& box) {
  return b.max_x < box.lo || b.min_x > box.hi || b.max_y < box.lo || b.min_y > box.hi;
}

bool all_inside(const Polyline2& pixels, const PixelBox& box) {
  return std::all_of(pixels.begin(), pixels.end(), [&](const auto& p) { return box.contains(p); });
}

// Liang-Barsky: the parameter range [t0, t1] of segment a -> b inside the box, if any.
bool clip_segment(const Eigen::Vector2d& a, const Eigen::Vector2d& b, const PixelBox& box, double& t0,
                  double& t1) {
  t0 = 0.0;
  t1 = 1.0;
  const Eigen::Vector2d d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x() - box.lo, box.hi - a.x(), a.y() - box.lo, box.hi - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0.0) {
      if (q[i] < 0.0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0.0) {
      t0 = std::max(t0, t);
    } else {
      t1 = std::min(t1, t);
    }
    if (t0 > t1) return false;
  }
  return true;
}

// One Sutherland-Hodgman pass against the half-plane inside(p) with boundary crossing().
template <typename Inside, typename Cross>
Polyline2 clip_pass(const Polyline2& ring, Inside inside, Cross crossing) {
  Polyline2 out;
  if (ring.empty()) return out;
  Eigen::Vector2d prev = ring.back();
  for (const auto& cur : ring) {
    const bool cur_in = inside(cur);
    if (cur_in != inside(prev)) out.push_back(crossing(prev, cur));
    if (cur_in) out.push_back(cur);
    prev = cur;
  }
  return out;
}

// Runs of consecutive visible pieces of a pixel polyline clipped to the box (Liang-Barsky);
// a clipped end closes its run.
std::vector<Polyline2> visible_runs(const Polyline2& pixels, const PixelBox& box) {
  std::vector<Polyline2> runs;
  bool run_open = false;
  for (std::size_t i = 0; i + 1 < pixels.size(); ++i) {
    double t0 = 0.0, t1 = 1.0;
    const Eigen::Vector2d& a = pixels[i];
    const Eigen::Vector2d& b = pixels[i + 1];
    if (!clip_segment(a, b, box, t0, t1)) {
      run_open = false;
      continue;
    }
    if (!run_open || t0 > 0.0) runs.push_back({a + t0 * (b - a)});
    runs.back().push_back(a + t1 * (b - a));
    run_open = t1 >= 1.0;
  }
  return runs;
}

// A disc as a polygon with enough vertices that its radius error stays below ~1/100 px.
Polyline2 disc(const Eigen::Vector2d& centre, double radius) {
  const int n = std::clamp(static_cast<int>(std::ceil(2.0 * std::numbers::pi * radius)), 16, 128);
  // Scale so the polygon's area equals the disc's (vertices slightly outside the circle).
  const double area_scale = std::sqrt((2.0 * std::numbers::pi / n) / std::sin(2.0 * std::numbers::pi / n));
  Polyline2 ring;
  ring.reserve(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * std::numbers::pi * i / n;
    ring.push_back(centre + radius * area_scale * Eigen::Vector2d(std::cos(a), std::sin(a)));
  }
  return ring;
}

// Joins turning less than this (radians) need no round join: the gap wedge outside the turn
// is under 0.05 px wide for a 12 px line.
constexpr double kStraightJoin = 0.5 * std::numbers::pi / 180.0;

bool needs_round_join(const Eigen::Vector2d& before, const Eigen::Vector2d& at,
                      const Eigen::Vector2d& after) {
  const Eigen::Vector2d u = at - before;
  const Eigen::Vector2d v = after - at;
  const double angle = std::atan2(std::abs(u.x() * v.y() - u.y() * v.x()), u.dot(v));
  return !(angle < kStraightJoin);
}

// A stroke = the rectangles of its segments (one primitive: consecutive rectangles abut exactly
// along their shared end, so their windings add up without a seam) plus round caps at both
// ends and round joins where it turns (merged by maximum).
void add_stroke(CoverageRaster& raster, const Polyline2& run, double radius) {
  for (std::size_t i = 0; i + 1 < run.size(); ++i) {
    const Eigen::Vector2d d = run[i + 1] - run[i];
    const double length = d.norm();
    if (!(length > 0.0)) continue;
    const Eigen::Vector2d n = Eigen::Vector2d(-d.y(), d.x()) * (radius / length);
    raster.add_ring({run[i] + n, run[i + 1] + n, run[i + 1] - n, run[i] - n});
  }
  raster.commit_max();
  for (std::size_t i = 0; i < run.size(); ++i) {
    const bool end = i == 0 || i + 1 == run.size();
    if (!end && !needs_round_join(run[i - 1], run[i], run[i + 1])) continue;
    raster.add_ring(disc(run[i], radius));
    raster.commit_max();
  }
}

// One spare raster per thread: allocating and zeroing two 16 MB buffers per image would cost
// more than drawing the map. A raster is only returned clean (composite() leaves it so; an
// exception mid-shape is cleared here).
thread_local std::unique_ptr<CoverageRaster> spare_raster;

std::unique_ptr<CoverageRaster> acquire_raster(int width, int height) {
  if (spare_raster && spare_raster->width() == width && spare_raster->height() == height)
    return std::move(spare_raster);
  return std::make_unique<CoverageRaster>(width, height);
}

void release_raster(std::unique_ptr<CoverageRaster> raster) {
  if (!raster->clean()) raster->clear();
  raster->set_row_window(0, raster->height() - 1);
  spare_raster = std::move(raster);
}

}  // namespace

Polyline2 clip_ring_to_box(const Polyline2& ring, double lo, double hi) {
  const auto at_x = [](double x) {
    return [x](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      const double t = (x - a.x()) / (b.x() - a.x());
      return Eigen::Vector2d(x, a.y() + t * (b.y() - a.y()));
    };
  };
  const auto at_y = [](double y) {
    return [y](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
      const double t = (y - a.y()) / (b.y() - a.y());
      return Eigen::Vector2d(a.x() + t * (b.x() - a.x()), y);
    };
  };
  Polyline2 out = clip_pass(
      ring, [lo](const auto& p) { return p.x() >= lo; }, at_x(lo));
  out = clip_pass(
      out, [hi](const auto& p) { return p.x() <= hi; }, at_x(hi));
  out = clip_pass(
      out, [lo](const auto& p) { return p.y() >= lo; }, at_y(lo));
  out = clip_pass(
      out, [hi](const auto& p) { return p.y() <= hi; }, at_y(hi));
  return out;
}

BevPainter::BevPainter(cv::Mat& image, const BevCanvas& canvas, EdgeMode edges, cv::Range rows)
    : image_(image),
      canvas_(canvas),
      edges_(edges),
      rows_(rows == cv::Range::all() ? cv::Range(0, image.rows) : rows) {
  TBV_CHECK((image.type() == CV_8UC3 || image.type() == CV_8UC1) && image.rows == canvas.size_px() &&
                image.cols == canvas.size_px(),
            "bev painter", "image must be CV_8UC3 or CV_8UC1 of {0}x{0} (got type {1}, {2}x{3})",
            canvas.size_px(), image.type(), image.cols, image.rows);
  TBV_CHECK(edges_ == EdgeMode::AntiAliased || rows_ == cv::Range(0, image.rows), "bev painter",
            "a row window needs anti-aliased edges");
  if (edges_ == EdgeMode::AntiAliased) {
    coverage_ = acquire_raster(image.cols, image.rows);
    coverage_->set_row_window(rows_.start, rows_.end - 1);
  }
}

bool BevPainter::misses_rows(double min_y, double max_y) const {
  // Pixel row r spans [r - 0.5, r + 0.5); two rows of slack keep this a pure shortcut.
  return max_y < rows_.start - 2.0 || min_y > rows_.end + 1.0;
}

BevPainter::~BevPainter() {
  if (coverage_) release_raster(std::move(coverage_));
}

bool BevPainter::fill_polygon(const Polyline2& ring, Rgb colour) {
  return fill_polygons({ring}, colour) > 0;
}

int BevPainter::fill_polygons(const std::vector<Polyline2>& rings, Rgb colour) {
  const PixelBox box = clip_box(canvas_, kClipMarginPx);
  int reached = 0;
  Polyline2 pixels;
  for (const Polyline2& ring : rings) {
    if (ring.size() < 3 || !to_pixels(canvas_, ring, pixels)) continue;
    const Bounds bounds = bounds_of(pixels);
    if (bbox_misses(bounds, box) || misses_rows(bounds.min_y, bounds.max_y)) continue;
    if (!all_inside(pixels, box)) pixels = clip_ring_to_box(pixels, box.lo, box.hi);
    if (pixels.size() < 3) continue;
    ++reached;
    if (coverage_) {
      coverage_->add_ring(pixels);
      continue;
    }
    std::vector<std::vector<cv::Point>> contour(1);
    contour[0].reserve(pixels.size());
    for (const auto& p : pixels) contour[0].push_back(BevCanvas::to_fixed(p, kDrawShift));
    cv::fillPoly(image_, contour, scalar_of(colour), cv::LINE_8, kDrawShift);
  }
  if (coverage_ && reached > 0) coverage_->composite(image_, colour);
  return reached;
}

bool BevPainter::stroke_polyline(const Polyline2& polyline, Rgb colour, double width_px) {
  Polyline2 pixels;
  if (polyline.size() < 2 || !(width_px > 0.0) || !to_pixels(canvas_, polyline, pixels)) return false;
  const double radius = 0.5 * width_px;
  const PixelBox box = clip_box(canvas_, kClipMarginPx + radius);
  const Bounds bounds = bounds_of(pixels);
  if (bbox_misses(bounds, box) || misses_rows(bounds.min_y - radius, bounds.max_y + radius)) return false;
  const std::vector<Polyline2> runs = visible_runs(pixels, box);
  if (runs.empty()) return false;
  if (!coverage_) {
    std::vector<std::vector<cv::Point>> fixed;
    for (const auto& run : runs) {
      fixed.emplace_back();
      for (const auto& p : run) fixed.back().push_back(BevCanvas::to_fixed(p, kDrawShift));
    }
    const int thickness = std::max(1, static_cast<int>(std::lround(width_px)));
    cv::polylines(image_, fixed, false, scalar_of(colour), thickness, cv::LINE_8, kDrawShift);
    return true;
  }
  for (const auto& run : runs) add_stroke(*coverage_, run, radius);
  coverage_->composite(image_, colour);
  return true;
}

}  // namespace tbv
