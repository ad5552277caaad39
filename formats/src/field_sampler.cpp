#include "autogdm/formats/field_sampler.hpp"

#include <algorithm>
#include <cmath>

namespace autogdm {

FieldSampler::FieldSampler(std::shared_ptr<const FieldFile> file, size_t cache_bytes)
    : file_(std::move(file)) {
  size_t frame_bytes = file_->meta().frame_values() * sizeof(float);
  cache_frames_ = std::max<size_t>(1, cache_bytes / std::max<size_t>(frame_bytes, 1));
}

void FieldSampler::load_all() {
  std::vector<std::shared_ptr<const std::vector<float>>> frames;
  for (size_t k = 0; k < file_->frame_count(); ++k) {
    frames.push_back(std::make_shared<const std::vector<float>>(file_->read_frame(k)));
  }
  std::lock_guard lock(mutex_);
  all_ = std::move(frames);
  cache_.clear();
  lru_.clear();
}

std::shared_ptr<const std::vector<float>> FieldSampler::frame(size_t k) const {
  if (!all_.empty()) return all_.at(k);
  std::lock_guard lock(mutex_);
  auto it = cache_.find(k);
  if (it != cache_.end()) {
    lru_.splice(lru_.begin(), lru_, it->second.second);
    return it->second.first;
  }
  ++misses_;
  auto values = std::make_shared<const std::vector<float>>(file_->read_frame(k));
  if (cache_.size() >= cache_frames_) {
    cache_.erase(lru_.back());
    lru_.pop_back();
  }
  lru_.push_front(k);
  cache_[k] = {values, lru_.begin()};
  return values;
}

float FieldSampler::spatial(const std::vector<float>& f, double x, double y, double z,
                            int component) const {
  const Grid3& g = file_->meta().grid;
  int components = file_->meta().components();
  // Continuous index of the point relative to cell centres.
  double u[3] = {(x - g.origin[0]) / g.cell - 0.5, (y - g.origin[1]) / g.cell - 0.5,
                 (z - g.origin[2]) / g.cell - 0.5};
  int n[3] = {g.nx, g.ny, g.nz};
  int lo[3];
  double w[3];
  for (int a = 0; a < 3; ++a) {
    double c = std::clamp(u[a], 0.0, double(n[a] - 1));
    lo[a] = std::min(int(std::floor(c)), std::max(n[a] - 2, 0));
    w[a] = n[a] > 1 ? c - lo[a] : 0.0;
  }
  auto at = [&](int i, int j, int k) {
    i = std::min(i, n[0] - 1);
    j = std::min(j, n[1] - 1);
    k = std::min(k, n[2] - 1);
    return double(f[g.index(i, j, k) * components + component]);
  };
  double result = 0;
  for (int dk = 0; dk < 2; ++dk) {
    for (int dj = 0; dj < 2; ++dj) {
      for (int di = 0; di < 2; ++di) {
        double weight = (di ? w[0] : 1 - w[0]) * (dj ? w[1] : 1 - w[1]) * (dk ? w[2] : 1 - w[2]);
        if (weight != 0) result += weight * at(lo[0] + di, lo[1] + dj, lo[2] + dk);
      }
    }
  }
  return float(result);
}

float FieldSampler::value(double x, double y, double z, double t, TimeMode mode,
                          int component) const {
  const std::vector<double>& times = file_->times();
  auto after = std::upper_bound(times.begin(), times.end(), t);
  size_t k1 = size_t(after - times.begin());
  size_t k0 = k1 == 0 ? 0 : k1 - 1;
  bool blend = mode == TimeMode::kLinear && k1 > 0 && k1 < times.size();
  // In-memory mode reads the frames directly: no lock, no reference counting.
  std::shared_ptr<const std::vector<float>> held0, held1;
  const std::vector<float>& f0 = all_.empty() ? *(held0 = frame(k0)) : *all_[k0];
  float a = spatial(f0, x, y, z, component);
  if (!blend) return a;
  const std::vector<float>& f1 = all_.empty() ? *(held1 = frame(k1)) : *all_[k1];
  double w = (t - times[k0]) / (times[k1] - times[k0]);
  return float((1 - w) * a + w * spatial(f1, x, y, z, component));
}

std::array<float, 3> FieldSampler::wind(double x, double y, double z, double t,
                                        TimeMode mode) const {
  return {value(x, y, z, t, mode, 0), value(x, y, z, t, mode, 1), value(x, y, z, t, mode, 2)};
}

}  // namespace autogdm
