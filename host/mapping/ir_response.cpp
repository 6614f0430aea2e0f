#include "khep/mapping/ir_response.hpp"

#include <stdexcept>

namespace khep::mapping {

namespace {
// a * b / c rounded to nearest, halves away from zero; c > 0.
int64_t MulDivRound(int64_t a, int64_t b, int64_t c) {
  const int64_t p = a * b;
  return p >= 0 ? (p + c / 2) / c : -((-p + c / 2) / c);
}
}  // namespace

std::vector<IrCurvePoint> IrResponse::RnrSdkWhiteTable() {
  return {{8000, 1023}, {10000, 1000}, {20000, 450}, {30000, 275}, {40000, 190}, {50000, 150},
          {60000, 125}, {70000, 110},  {80000, 100}, {90000, 90},  {100000, 80}};
}

IrResponse::IrResponse(std::vector<IrCurvePoint> points) : pts_(std::move(points)) {
  if (pts_.size() < 2) throw std::invalid_argument("IrResponse: need at least 2 points");
  for (size_t i = 1; i < pts_.size(); i++) {
    if (pts_[i].distance_um <= pts_[i - 1].distance_um || pts_[i].raw >= pts_[i - 1].raw)
      throw std::invalid_argument("IrResponse: distances must increase and raw values decrease");
  }
}

int32_t IrResponse::RawAt(int32_t d) const {
  if (d <= pts_.front().distance_um) return pts_.front().raw;
  if (d >= pts_.back().distance_um) return pts_.back().raw;
  size_t i = 1;
  while (pts_[i].distance_um < d) i++;
  const IrCurvePoint& a = pts_[i - 1];
  const IrCurvePoint& b = pts_[i];
  return static_cast<int32_t>(
      a.raw + MulDivRound(b.raw - a.raw, d - a.distance_um, b.distance_um - a.distance_um));
}

int32_t IrResponse::DistanceAt(int32_t raw) const {
  if (raw >= pts_.front().raw) return pts_.front().distance_um;
  if (raw <= pts_.back().raw) return pts_.back().distance_um;
  size_t i = 1;
  while (pts_[i].raw > raw) i++;
  const IrCurvePoint& a = pts_[i - 1];
  const IrCurvePoint& b = pts_[i];
  return static_cast<int32_t>(
      a.distance_um + MulDivRound(b.distance_um - a.distance_um, a.raw - raw, a.raw - b.raw));
}

int32_t IrResponse::SlopeRawPerM(int32_t d) const {
  auto seg = [this](size_t i) {  // slope of segment i-1 .. i, raw per metre
    return static_cast<int32_t>(MulDivRound(pts_[i - 1].raw - pts_[i].raw, 1000000,
                                            pts_[i].distance_um - pts_[i - 1].distance_um));
  };
  if (d <= pts_.front().distance_um) return seg(1);
  if (d >= pts_.back().distance_um) return seg(pts_.size() - 1);
  size_t i = 1;
  while (pts_[i].distance_um < d) i++;
  if (pts_[i].distance_um == d && i + 1 < pts_.size()) return (seg(i) + seg(i + 1)) / 2;
  return seg(i);
}

}  // namespace khep::mapping
