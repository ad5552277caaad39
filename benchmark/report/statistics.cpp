#include "report/statistics.hpp"

#include <algorithm>
#include <cmath>

#include "autogdm/pipeline/random.hpp"

namespace autogdm {

Estimate bootstrap_mean(const std::vector<double>& values, int resamples, uint64_t seed) {
  Estimate e;
  e.n = int(values.size());
  if (values.empty()) return e;
  double sum = 0;
  for (double v : values) sum += v;
  e.mean = sum / double(values.size());
  if (resamples <= 0 || values.size() == 1) {
    e.low = e.high = e.mean;
    return e;
  }
  Rng rng(seed);
  std::vector<double> means(static_cast<size_t>(resamples));
  long long last = (long long)values.size() - 1;
  for (double& m : means) {
    double s = 0;
    for (size_t k = 0; k < values.size(); ++k) s += values[size_t(rng.uniform_int(0, last))];
    m = s / double(values.size());
  }
  std::sort(means.begin(), means.end());
  auto quantile = [&](double q) {
    double at = q * double(means.size() - 1);
    size_t lo = size_t(std::floor(at));
    size_t hi = std::min(lo + 1, means.size() - 1);
    return means[lo] + (at - double(lo)) * (means[hi] - means[lo]);
  };
  e.low = quantile(0.025);
  e.high = quantile(0.975);
  return e;
}

double paired_bootstrap_p(const std::vector<double>& a, const std::vector<double>& b, int resamples,
                          uint64_t seed) {
  size_t n = std::min(a.size(), b.size());
  if (n == 0 || resamples <= 0) return 1;
  std::vector<double> d(n);
  double mean = 0;
  for (size_t k = 0; k < n; ++k) mean += (d[k] = a[k] - b[k]);
  mean /= double(n);
  for (double& x : d) x -= mean;  // the null: no difference
  double observed = std::abs(mean);
  if (observed < 1e-12) return 1;
  Rng rng(seed);
  long long extreme = 0, last = (long long)n - 1;
  for (int r = 0; r < resamples; ++r) {
    double s = 0;
    for (size_t k = 0; k < n; ++k) s += d[size_t(rng.uniform_int(0, last))];
    if (std::abs(s / double(n)) >= observed - 1e-12) ++extreme;
  }
  // Counting the observed sample itself keeps p above zero (Davison & Hinkley).
  return double(extreme + 1) / double(resamples + 1);
}

}  // namespace autogdm
