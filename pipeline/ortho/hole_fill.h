#pragma once
// Filling the gaps of the orthoimage: bounded hole filling by default (replaces the reference's
// Delaunay interpolation, docs/method.md §4.9 step 6 and §11 items 6 and 9), and that
// interpolation itself for reference parity (ortho.fill, fill_linear_triangulation below).
//
// Which pixels: the holes INSIDE the observed region, defined as the morphological closing of
// the observed mask with a (2k+1)x(2k+1) square (k = max_px) minus the observed pixels. A closing
// fills gaps narrower than about 2k pixels and does not grow the region's outer boundary, so
// nothing outside the observed area is invented (those pixels stay 0 = never observed). The
// canvas edge is a crop, not a boundary of the observation: gaps that reach it are closed too
// (neutral morphology border).
// Colour: grown inward from the hole's rim, one 8-neighbour ring per pass, each new pixel the
// mean of its already known 8-neighbours (rounded), reading only the previous pass: the result is
// independent of evaluation order and thread count. At most 2k+1 passes.
#include <opencv2/core.hpp>

#include <cstddef>

namespace tbv {

inline constexpr std::uint8_t kValidObserved = 255;
inline constexpr std::uint8_t kValidFilled = 128;
inline constexpr std::uint8_t kValidNever = 0;

/// rgb: CV_8UC3; valid: CV_8U with 255 (observed) or 0. Fills holes as described, marks them
/// 128 in `valid`, returns how many pixels were filled. max_px <= 0 does nothing.
std::size_t fill_holes(cv::Mat& rgb, cv::Mat& valid, int max_px);

/// The reference's densification (docs/method.md §4.9 step 6, ortho.fill: linear_triangulation):
/// every unobserved pixel inside the convex hull of the observed pixel centres gets the linear
/// interpolation, per channel, over the Delaunay triangulation of the observed pixels (rounded
/// to the nearest level; the reference truncates), and is marked 128; pixels outside the hull
/// stay 0. Observed pixels keep their values. Only observed pixels with an unobserved
/// 8-neighbour (or on the canvas edge) are triangulated: a Delaunay triangle over an unobserved
/// pixel never has a vertex whose 8 neighbours are all observed (one of them would lie inside
/// its circumcircle), so the result is that of the full triangulation at a fraction of the cost.
/// Deterministic (points inserted in row-major order, triangles filled in the order OpenCV's
/// Subdiv2D lists them; a pixel on a shared edge takes the first). Fewer than 3 observed pixels,
/// or all on one line: nothing is filled. Returns the number of filled pixels.
std::size_t fill_linear_triangulation(cv::Mat& rgb, cv::Mat& valid);

}  // namespace tbv
