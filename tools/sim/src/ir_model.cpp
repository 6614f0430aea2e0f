#include "khep/sim/ir_model.hpp"

#include <algorithm>

#include "khep/mapping/monotone_cubic.hpp"

namespace khep::sim {

double LampFraction(double d_mm) {
  // Value against distance for dark 500 / bright 50, as fractions of 450.
  static const mapping::MonotoneCubic curve({{0, 1.0},
                                             {75, (500.0 - 75) / 450},
                                             {100, (500.0 - 100) / 450},
                                             {200, (500.0 - 250) / 450},
                                             {550, (500.0 - 400) / 450},
                                             {900, (500.0 - 450) / 450},
                                             {2000, 0.0}});
  return std::clamp(curve(d_mm), 0.0, 1.0);
}

}  // namespace khep::sim
