#include "khep/world/world.hpp"

namespace khep::world {

std::array<IrPose, kIrCount> DefaultIrPoses() {
  // Hardware sheet section 1, Webots Khepera2 column (mm, degrees).
  static const double kTable[kIrCount][3] = {{15, 27, 63},   {22, 21, 34},   {29, 7, 0},
                                             {29, -7, 0},    {22, -21, -36}, {15, -27, -68},
                                             {-29, -7, 180}, {-29, 7, 180}};
  std::array<IrPose, kIrCount> p{};
  for (int k = 0; k < kIrCount; ++k) {
    p[k].x_m = kTable[k][0] / 1000.0;
    p[k].y_m = kTable[k][1] / 1000.0;
    p[k].theta_rad = kTable[k][2] * kDegToRad;
  }
  return p;
}

std::vector<mapping::IrCurvePoint> DefaultIrCurve() {
  std::vector<mapping::IrCurvePoint> c = mapping::IrResponse::RnrSdkWhiteTable();
  c.insert(c.begin(), mapping::IrCurvePoint{0, 1529});
  return c;
}

World MakeWorld(const mapping::MapImage& map, const Pose2& start) {
  World w;
  w.name = "test";
  w.map = map;
  w.start = start;
  w.nest.x_m = start.x_m;
  w.nest.y_m = start.y_m;
  w.ir.poses = DefaultIrPoses();
  return w;
}

}  // namespace khep::world
