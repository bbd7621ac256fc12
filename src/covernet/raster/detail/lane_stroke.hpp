#pragma once
// The fast path's lanes: a thick centerline as the pixels whose centres lie within a
// radius of one of its segments (a chain of capsules), each row of a capsule one span
// fill. cv::polylines at 5 px draws each ~10 px segment as a filled quad plus a round cap
// (a circle polygon built with sines and filled), with a clip and a fixed-point set-up per
// segment: ~40% of the fast render on mini_train. The capsule's span on a row is closed
// form (the convex hull of its slab's and its two discs' spans), so a segment costs a
// few arithmetic operations per row it covers. The picture is the same thick line; the
// pixels on its rim differ from OpenCV's here and there (its caps are circles about
// rounded centres): tests/raster/lane_stroke_test.cpp measures by how much.

#include <cstdint>
#include <span>
#include <vector>

#include <opencv2/core.hpp>

#include "covernet/geometry/pose2.hpp"

namespace covernet::raster::detail {

// The radius whose capsules best match cv::line at thickness 5 (LINE_8, 4 sub-pixel
// bits), which fills ~7 px across: intersection over union 0.975 on 1 m-step
// centerlines, 0.9% of OpenCV's pixels missed (radii 3.4 / 3.45 / 3.55: 0.965 / 0.972 /
// 0.971; lane_stroke_test.cpp measures it).
inline constexpr double kCvLine5pxRadiusPx = 3.5;

// Sets labels(r, c) = label for every pixel (c, r) (OpenCV's convention: pixel centres at
// integer coordinates, x = column, y = row) within radius_px of segment a-b, inclusive.
// labels CV_8UC1; pixels outside the image are skipped. a == b draws a disc.
void stroke_segment(cv::Mat& labels, geometry::Vec2 a, geometry::Vec2 b, double radius_px, std::uint8_t label);

// The segments of a polyline (points in pixels), as stroke_segment each.
void stroke_polyline(cv::Mat& labels, std::span<const geometry::Vec2> points, double radius_px, std::uint8_t label);

// How far a merged chord may pass from the points it replaces, px. The map's straight
// lanes are exactly collinear at 1 m steps (their points are off a line by rounding
// only), so any small tolerance merges them; on curves 0.05 px merges little. A pixel
// can only change where its centre is within this of the stroke's rim.
inline constexpr double kLaneMergeTolerancePx = 0.05;

// The polyline `points` with runs of nearly collinear points replaced by their chord:
// out keeps the first and last points and, of the rest, those where the line turns by
// more than the tolerance. Every dropped point lies within tolerance_px of the chord
// that replaces it (and the chord within tolerance_px of the points' polyline), so the
// capsules of radius r of `out` and of `points` differ only at pixels whose distance to
// the polyline is within tolerance_px of r. Why: a straight 50 m lane is 50 capsules,
// each stroking its ends' rows again (a vertical 10 px segment covers 17 rows); as one
// capsule it is 1 set-up and 507 rows. Greedy from the first point, one pass: the
// directions from the chord's start that pass within tolerance of every point so far
// form a wedge, narrowed at each point; the chord ends where the next point leaves it
// or comes nearer the start than one before it (a lane turning back).
void merge_collinear(std::span<const geometry::Vec2> points, double tolerance_px, std::vector<geometry::Vec2>& out);

}  // namespace covernet::raster::detail
