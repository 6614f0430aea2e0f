#include "khep/localisation/ir_calibration.hpp"

#include <algorithm>

#include "khep/localisation/fx_math.hpp"

namespace khep::localisation {

bool IrCalibrationValid(const IrSensorCalibration& c) {
  return c.floor_raw >= 0 && c.floor_raw <= 600 && c.gain_q16 >= 16384 && c.gain_q16 <= 262144 &&
         c.exponent_q16 >= 32768 && c.exponent_q16 <= 163840;
}

IrShapeTable::IrShapeTable(const IrSensorCalibration& c) {
  table_.resize(static_cast<size_t>(kMaxReflected) + 1);
  table_[0] = 0;
  // s = s0 * (m / (gain * s0))^(1 / exponent), in base-2 logs (Q16.16):
  // log2 s = log2 s0 + (log2 m - log2 gain - log2 s0) / exponent.
  const int64_t log_s0 = fx::Log2(static_cast<uint64_t>(kIrShapeRefSignalRaw));
  const int64_t log_gain = fx::Log2(static_cast<uint64_t>(c.gain_q16)) - (16 << 16);
  for (int32_t m = 1; m <= kMaxReflected; m++) {
    const int64_t log_m = fx::Log2(static_cast<uint64_t>(m));
    const int64_t l = log_s0 + (log_m - log_gain - log_s0) * 65536 / c.exponent_q16;
    // 2^l = 2^16 * 2^(l - 16): Exp2Neg takes exponents <= 0; l < 16 keeps
    // s below 65536 counts, far above anything a reading means.
    const int64_t e = std::min<int64_t>(l - (16 << 16), -1);
    const uint64_t v = fx::Exp2Neg(static_cast<q16_16_t>(std::max<int64_t>(e, -(31 << 16))));
    table_[static_cast<size_t>(m)] = static_cast<int32_t>((v + (uint64_t{1} << 15)) >> 16);
  }
}

}  // namespace khep::localisation
