#include "covernet/trajset/control_profiles.hpp"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include "covernet/trajset/detail/support.hpp"

namespace covernet::trajset {

std::vector<double> GridAxis::values() const {
  std::vector<double> out;
  // Integer multiples of step, so that values do not drift (0 stays exactly 0).
  const double tolerance = step * 1e-3;
  for (long k = 0;; ++k) {
    const double v = min + static_cast<double>(k) * step;
    if (v > max + tolerance) break;
    out.push_back(std::abs(v) < tolerance ? 0.0 : v);
  }
  return out;
}

std::string GridAxis::validate(const std::string& name) const {
  using detail::invalid_field;
  if (!std::isfinite(min)) return invalid_field(name + ".min", min, "must be finite");
  if (!std::isfinite(max)) return invalid_field(name + ".max", max, "must be finite");
  if (!(step > 0.0) || !std::isfinite(step)) return invalid_field(name + ".step", step, "must be > 0 and finite");
  std::ostringstream rule;
  if (max < min) {
    rule << "must not be below min = " << min;
    return invalid_field(name + ".max", max, rule.str());
  }
  if ((max - min) / step > 1e5) {
    rule << "gives more than 100000 values from " << min << " to " << max;
    return invalid_field(name + ".step", step, rule.str());
  }
  return {};
}

std::string ControlGridOptions::validate() const {
  if (auto p = lateral_accel_mps2.validate("lateral_accel_mps2"); !p.empty()) return p;
  if (auto p = longitudinal_accel_mps2.validate("longitudinal_accel_mps2"); !p.empty()) return p;
  if (segment_ends_s.empty()) return "segment_ends_s = []: at least one segment end is needed";
  double previous = 0.0;
  for (std::size_t s = 0; s < segment_ends_s.size(); ++s) {
    const double end = segment_ends_s[s];
    if (!(end > previous) || !std::isfinite(end)) {
      std::ostringstream rule;
      rule << "must be finite and exceed the previous end (" << previous << ")";
      return detail::invalid_field("segment_ends_s[" + std::to_string(s) + "]", end, rule.str());
    }
    previous = end;
  }
  if (profile_count() > 5'000'000) {
    return detail::invalid_field("profile_count()", profile_count(),
                                 "must be <= 5000000 (coarsen the grids or use fewer segments)");
  }
  return {};
}

std::size_t ControlGridOptions::profile_count() const {
  const double per_segment = static_cast<double>(lateral_accel_mps2.values().size()) *
                             static_cast<double>(longitudinal_accel_mps2.values().size());
  const double total = std::pow(per_segment, static_cast<double>(segment_ends_s.size()));
  return total > 1e15 ? static_cast<std::size_t>(1e15) : static_cast<std::size_t>(total);
}

std::vector<ControlProfile> make_control_profiles(const ControlGridOptions& grid) {
  detail::throw_if_invalid("ControlGridOptions", grid.validate());
  const std::vector<double> lat = grid.lateral_accel_mps2.values();
  const std::vector<double> lon = grid.longitudinal_accel_mps2.values();
  const std::size_t per_segment = lat.size() * lon.size();
  const std::size_t segments = grid.segment_ends_s.size();
  const std::size_t total = grid.profile_count();
  std::vector<ControlProfile> profiles(total);
  for (std::size_t i = 0; i < total; ++i) {
    ControlProfile& p = profiles[i];
    p.input = SteeringInput::kLateralAccel;
    std::size_t rest = i;
    p.segments.resize(segments);
    // Mixed radix, the last segment's digit fastest.
    for (std::size_t s = segments; s-- > 0;) {
      const std::size_t digit = rest % per_segment;
      rest /= per_segment;
      p.segments[s] = {grid.segment_ends_s[s], lat[digit / lon.size()], lon[digit % lon.size()]};
    }
  }
  return profiles;
}

namespace {
bool parse_axis(const std::string& spec, GridAxis& axis) {
  // MIN:MAX:STEP
  std::stringstream in(spec);
  std::string a, b, c, extra;
  if (!std::getline(in, a, ':') || !std::getline(in, b, ':') || !std::getline(in, c, ':') ||
      std::getline(in, extra)) {
    return false;
  }
  char* end = nullptr;
  GridAxis out;
  out.min = std::strtod(a.c_str(), &end);
  if (a.empty() || *end) return false;
  out.max = std::strtod(b.c_str(), &end);
  if (b.empty() || *end) return false;
  out.step = std::strtod(c.c_str(), &end);
  if (c.empty() || *end) return false;
  axis = out;
  return true;
}
}  // namespace

std::string parse_control_grid(const std::string& text, ControlGridOptions& grid) {
  std::stringstream in(text);
  std::string part;
  ControlGridOptions out = grid;
  while (std::getline(in, part, ',')) {
    const auto eq = part.find('=');
    const std::string key = part.substr(0, eq);
    GridAxis* axis = key == "lat" ? &out.lateral_accel_mps2
                     : key == "lon" ? &out.longitudinal_accel_mps2
                                    : nullptr;
    if (eq == std::string::npos || axis == nullptr) {
      return "'" + part + "' is not lat=MIN:MAX:STEP or lon=MIN:MAX:STEP";
    }
    if (!parse_axis(part.substr(eq + 1), *axis)) {
      return "'" + part + "': expected " + key + "=MIN:MAX:STEP with numbers";
    }
  }
  if (const std::string p = out.validate(); !p.empty()) return p;
  grid = out;
  return {};
}

}  // namespace covernet::trajset
