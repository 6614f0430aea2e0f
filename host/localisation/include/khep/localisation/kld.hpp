// KLD-sampling bound (Fox, "Adapting the sample size in particle filters
// through KLD-sampling", IJRR 22(12), 2003; Thrun et al., Probabilistic
// Robotics, Table 8.4): the number of particles needed so that, with
// probability 1 - delta, the Kullback-Leibler distance between the
// sample-based estimate and the true posterior stays below epsilon, when the
// posterior occupies k bins:
//   n(k) = (k - 1) / (2 epsilon) * (1 - 2 / (9 (k - 1))
//          + sqrt(2 / (9 (k - 1))) * z_{1-delta})^3
// (the Wilson-Hilferty approximation of the chi-square quantile).
// z_{1-delta} is the upper normal QUANTILE (2.326 for delta = 0.01), not the
// probability 0.99 that some implementations pass in its place.
#pragma once

#include <khep/fixed.h>

#include <cstdint>

namespace khep::localisation {

// n(k), rounded up, integer-only. epsilon and z as Q16.16 (epsilon > 0).
// k <= 1 gives 0 (the caller's minimum applies); k is capped at 2^20.
uint32_t KldSampleCount(uint32_t k, q16_16_t epsilon, q16_16_t z);

}  // namespace khep::localisation
