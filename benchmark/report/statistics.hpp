#pragma once

#include <cstdint>
#include <vector>

namespace autogdm {

struct Estimate {
  double mean = 0;
  double low = 0, high = 0;  // 95 % percentile bootstrap interval
  int n = 0;
};

// Mean of `values` with a 95 % percentile bootstrap interval from `resamples` resamples with
// replacement (the empirical bootstrap the paper uses). Deterministic for a seed.
Estimate bootstrap_mean(const std::vector<double>& values, int resamples, uint64_t seed);

// Two-sided paired bootstrap p-value for "mean(a - b) = 0" over paired runs: resample the
// differences, centred on zero (the null), and count means at least as far from zero as the
// observed one. Returns 1 for no pairs or identical pairs.
double paired_bootstrap_p(const std::vector<double>& a, const std::vector<double>& b, int resamples,
                          uint64_t seed);

}  // namespace autogdm
