#pragma once

#include <array>
#include <atomic>
#include <list>
#include <memory>
#include <mutex>
#include <unordered_map>
#include <vector>

#include "autogdm/formats/field_file.hpp"

namespace autogdm {

enum class TimeMode {
  kHold,   // the frame at or before t (the Sniffy Bug simulator's 1 s gas updates)
  kLinear  // linear between the frames around t
};

// Values of a field at any point and time: trilinear in space between cell centres (points
// outside the grid take the nearest edge value), hold or linear in time (clamped to the first and
// last frame). Frames come from an LRU cache bounded by a memory budget, or all from memory after
// load_all(). Safe to call from many threads.
class FieldSampler {
 public:
  explicit FieldSampler(std::shared_ptr<const FieldFile> file, size_t cache_bytes = size_t(256)
                                                                                    << 20);

  void load_all();
  std::shared_ptr<const std::vector<float>> frame(size_t k) const;
  float value(double x, double y, double z, double t, TimeMode mode, int component = 0) const;
  std::array<float, 3> wind(double x, double y, double z, double t, TimeMode mode) const;

  const FieldFile& file() const { return *file_; }
  size_t cache_misses() const { return misses_.load(); }

 private:
  float spatial(const std::vector<float>& frame, double x, double y, double z, int component) const;

  std::shared_ptr<const FieldFile> file_;
  size_t cache_frames_;
  std::vector<std::shared_ptr<const std::vector<float>>> all_;
  mutable std::mutex mutex_;
  mutable std::list<size_t> lru_;
  mutable std::unordered_map<
      size_t, std::pair<std::shared_ptr<const std::vector<float>>, std::list<size_t>::iterator>>
      cache_;
  mutable std::atomic<size_t> misses_{0};
};

}  // namespace autogdm
