#pragma once
// A port of the parts of FITPACK (P. Dierckx) that scipy's splprep / splev use for an
// open parametric curve: parcur with iopt = 0, ipar = 0 (chord-length parameters in
// [0, 1]), unit weights, nest = m + 2k; and splev with extrapolation (ext = 0). The
// devkit's OffRoadRate fits such a spline (k = 3, s = 0.1) to every predicted mode, so
// an exact port is what lets our OffRoadRate agree with the devkit at the drivable-area
// boundary. Arithmetic follows the Fortran statement by statement, including its
// single-precision constants (0.1e0, 0.9e0, 0.4e-01, 0.1e-02).

#include <cstddef>
#include <vector>

#include "covernet/geometry/pose2.hpp"

namespace covernet::eval {

struct ParametricSpline {
  int degree = 3;                 // k
  std::vector<double> knots;      // t, n of them
  std::vector<double> coeff_x;    // n - k - 1 B-spline coefficients per coordinate
  std::vector<double> coeff_y;
  double residual = 0.0;          // fp: summed squared distance to the points, m^2
  int ier = 0;                    // FITPACK's flag (<= 0 fine; 1..3 scipy warns only)
};

// splprep([x, y], k=degree, s=smoothing) for points with no two consecutive equal (the
// chord lengths must be positive) and more than `degree` of them. Throws
// std::invalid_argument where FITPACK would return ier = 10.
ParametricSpline fit_parametric_spline(const std::vector<geometry::Vec2>& points, int degree,
                                       double smoothing);

// splev(u, tck) for each parameter (outside [0, 1] extrapolates like ext = 0).
std::vector<geometry::Vec2> evaluate_spline(const ParametricSpline& spline,
                                            const std::vector<double>& parameters);

// numpy.linspace(0, 1, count) as numpy computes it: i * (1 / (count - 1)), last = 1.
std::vector<double> linspace01(std::size_t count);

}  // namespace covernet::eval
