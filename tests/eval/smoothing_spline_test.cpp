#include "covernet/eval/detail/smoothing_spline.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "covernet/io/atomic_file.hpp"

namespace covernet::eval {
namespace {

// scipy's splprep / splev on the curves of fixtures/splines_devkit.json (made by
// fixtures/make_spline_fixture.py, synthetic curves).
nlohmann::json spline_fixture() {
  return nlohmann::json::parse(
      io::read_file(std::filesystem::path(COVERNET_SOURCE_DIR) / "tests/eval/fixtures/splines_devkit.json"));
}

void expect_close(double ours, double scipy, double tol, const std::string& what) {
  EXPECT_LE(std::abs(ours - scipy), tol * std::max(1.0, std::abs(scipy))) << what << ": " << ours << " vs " << scipy;
}

TEST(SmoothingSpline, EqualsScipySplprepAndSplev) {
  const auto fixture = spline_fixture();
  ASSERT_GE(fixture.at("splines").size(), 8u);
  for (const auto& [name, c] : fixture.at("splines").items()) {
    std::vector<geometry::Vec2> pts;
    for (const auto& p : c.at("points")) pts.push_back({p.at(0).get<double>(), p.at(1).get<double>()});
    const ParametricSpline s = fit_parametric_spline(pts, 3, 0.1);
    EXPECT_EQ(s.ier, c.at("ier").get<int>()) << name;
    const auto knots = c.at("knots").get<std::vector<double>>();
    ASSERT_EQ(s.knots.size(), knots.size()) << name;
    for (std::size_t i = 0; i < knots.size(); ++i) expect_close(s.knots[i], knots[i], 1e-12, name + " knot");
    const auto cx = c.at("coeff_x").get<std::vector<double>>();
    const auto cy = c.at("coeff_y").get<std::vector<double>>();
    ASSERT_EQ(s.coeff_x.size(), cx.size()) << name;
    for (std::size_t i = 0; i < cx.size(); ++i) {
      expect_close(s.coeff_x[i], cx[i], 1e-9, name + " cx");
      expect_close(s.coeff_y[i], cy[i], 1e-9, name + " cy");
    }
    expect_close(s.residual, c.at("fp").get<double>(), 1e-6, name + " fp");
    const auto u = linspace01(200);
    const auto xy = evaluate_spline(s, u);
    const auto& every = c.at("every_10th");
    for (std::size_t j = 0; j < every.size(); ++j) {
      const std::size_t i = j < 20 ? j * 10 : 199;
      EXPECT_NEAR(xy[i].x, every[j].at(0).get<double>(), 1e-9) << name << " point " << i;
      EXPECT_NEAR(xy[i].y, every[j].at(1).get<double>(), 1e-9) << name << " point " << i;
    }
  }
}

TEST(SmoothingSpline, ZeroSmoothingInterpolates) {
  const std::vector<geometry::Vec2> pts = {{0, 0}, {1, 2}, {3, 3}, {6, 3.5}, {8, 2}, {9, 0}};
  const ParametricSpline s = fit_parametric_spline(pts, 3, 0.0);
  EXPECT_NEAR(s.residual, 0.0, 1e-20);
  EXPECT_EQ(s.knots.size(), pts.size() + 4);
  // At the chord-length parameters the curve passes through the points.
  std::vector<double> u = {0.0};
  double total = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) total += (pts[i] - pts[i - 1]).norm();
  double acc = 0;
  for (std::size_t i = 1; i < pts.size(); ++i) u.push_back((acc += (pts[i] - pts[i - 1]).norm()) / total);
  const auto xy = evaluate_spline(s, u);
  for (std::size_t i = 0; i < pts.size(); ++i) {
    EXPECT_NEAR(xy[i].x, pts[i].x, 1e-12);
    EXPECT_NEAR(xy[i].y, pts[i].y, 1e-12);
  }
}

TEST(SmoothingSpline, RejectsWhatFitpackRejects) {
  EXPECT_THROW(fit_parametric_spline({{0, 0}, {1, 1}, {2, 2}}, 3, 0.1), std::invalid_argument);
  EXPECT_THROW(fit_parametric_spline({{0, 0}, {1, 1}, {1, 1}, {2, 2}}, 3, 0.1), std::invalid_argument);
}

TEST(Linspace, AsNumpy) {
  const auto u = linspace01(200);
  EXPECT_EQ(u.front(), 0.0);
  EXPECT_EQ(u.back(), 1.0);
  EXPECT_EQ(u[7], 7 * (1.0 / 199));
}

}  // namespace
}  // namespace covernet::eval
