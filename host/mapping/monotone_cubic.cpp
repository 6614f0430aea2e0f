#include "khep/mapping/monotone_cubic.hpp"

#include <algorithm>
#include <cmath>

namespace khep::mapping {

MonotoneCubic::MonotoneCubic(std::vector<std::pair<double, double>> points) {
  std::sort(points.begin(), points.end());
  for (const auto& p : points) {
    x_.push_back(p.first);
    y_.push_back(p.second);
  }
  const size_t n = x_.size();
  m_.assign(n, 0);
  if (n < 2) return;
  std::vector<double> delta(n - 1);
  for (size_t i = 0; i + 1 < n; ++i) delta[i] = (y_[i + 1] - y_[i]) / (x_[i + 1] - x_[i]);
  m_[0] = delta[0];
  m_[n - 1] = delta[n - 2];
  for (size_t i = 1; i + 1 < n; ++i)
    m_[i] = (delta[i - 1] * delta[i] <= 0) ? 0 : (delta[i - 1] + delta[i]) / 2;
  // Fritsch-Carlson limiter keeps every segment monotone.
  for (size_t i = 0; i + 1 < n; ++i) {
    if (delta[i] == 0) {
      m_[i] = m_[i + 1] = 0;
      continue;
    }
    const double a = m_[i] / delta[i], b = m_[i + 1] / delta[i];
    const double h = a * a + b * b;
    if (h > 9) {
      const double t = 3 / std::sqrt(h);
      m_[i] = t * a * delta[i];
      m_[i + 1] = t * b * delta[i];
    }
  }
}

double MonotoneCubic::operator()(double x) const {
  if (x_.empty()) return 0;
  if (x <= x_.front()) return y_.front();
  if (x >= x_.back()) return y_.back();
  const size_t i = static_cast<size_t>(std::upper_bound(x_.begin(), x_.end(), x) - x_.begin()) - 1;
  const double h = x_[i + 1] - x_[i];
  const double t = (x - x_[i]) / h;
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * y_[i] + (t3 - 2 * t2 + t) * h * m_[i] +
         (-2 * t3 + 3 * t2) * y_[i + 1] + (t3 - t2) * h * m_[i + 1];
}

MonotoneCubic SmoothCurveMm(const IrResponse& curve) {
  std::vector<std::pair<double, double>> pts;
  pts.reserve(curve.points().size());
  for (const IrCurvePoint& p : curve.points()) pts.emplace_back(p.distance_um / 1000.0, p.raw);
  return MonotoneCubic(std::move(pts));
}

}  // namespace khep::mapping
