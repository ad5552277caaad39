#include "chunk_encoder.hpp"

#include <zstd.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace autogdm {

uint32_t hdf5_fletcher32(const uint8_t* data, size_t length) {
  uint32_t sum1 = 0, sum2 = 0;
  size_t words = length / 2;
  while (words) {
    size_t run = std::min<size_t>(words, 360);  // the most sums before a 32-bit overflow
    words -= run;
    for (size_t w = 0; w < run; ++w, data += 2) {
      sum1 += (uint32_t(data[0]) << 8) | uint32_t(data[1]);
      sum2 += sum1;
    }
    sum1 = (sum1 & 0xffff) + (sum1 >> 16);
    sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  }
  if (length % 2) {
    sum1 += uint32_t(*data) << 8;
    sum2 += sum1;
    sum1 = (sum1 & 0xffff) + (sum1 >> 16);
    sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  }
  sum1 = (sum1 & 0xffff) + (sum1 >> 16);
  sum2 = (sum2 & 0xffff) + (sum2 >> 16);
  return (sum2 << 16) | sum1;
}

ChunkEncoder::ChunkEncoder() : context_(ZSTD_createCCtx()) {
  if (!context_) throw std::bad_alloc();
}

ChunkEncoder::~ChunkEncoder() {
  ZSTD_freeCCtx(static_cast<ZSTD_CCtx*>(context_));
}

bool ChunkEncoder::encode(const float* values, size_t count, int level) {
  // Shuffle: byte b of element i goes to b * count + i (HDF5's shuffle for 4-byte elements).
  if (shuffled_.size() != count * 4) shuffled_.resize(count * 4);
  uint8_t* planes[4] = {shuffled_.data(), shuffled_.data() + count, shuffled_.data() + 2 * count,
                        shuffled_.data() + 3 * count};
  constexpr size_t kBlock = 256;
  for (size_t begin = 0; begin < count; begin += kBlock) {
    size_t n = std::min(kBlock, count - begin);
    uint32_t words[kBlock];
    std::memcpy(words, values + begin, n * 4);
    uint32_t any = 0, special = 0;
    for (size_t i = 0; i < n; ++i) {
      any |= words[i];
      special |= uint32_t((words[i] & 0x7f800000u) == 0x7f800000u);
    }
    if (special) return false;
    uint8_t *p0 = planes[0] + begin, *p1 = planes[1] + begin, *p2 = planes[2] + begin,
            *p3 = planes[3] + begin;
    if (!any) {
      for (uint8_t* plane : {p0, p1, p2, p3}) std::memset(plane, 0, n);
      continue;
    }
    for (size_t i = 0; i < n; ++i) {
      uint32_t w = words[i];
      p0[i] = uint8_t(w);
      p1[i] = uint8_t(w >> 8);
      p2[i] = uint8_t(w >> 16);
      p3[i] = uint8_t(w >> 24);
    }
  }
  // zstd, then the Fletcher-32 sum of the compressed bytes appended little-endian.
  size_t bound = ZSTD_compressBound(shuffled_.size()) + 4;
  if (out_.size() < bound) out_.resize(bound);
  size_t n = ZSTD_compressCCtx(static_cast<ZSTD_CCtx*>(context_), out_.data(), bound - 4,
                               shuffled_.data(), shuffled_.size(), level);
  if (ZSTD_isError(n)) throw std::runtime_error(std::string("zstd: ") + ZSTD_getErrorName(n));
  uint32_t sum = hdf5_fletcher32(out_.data(), n);
  for (int b = 0; b < 4; ++b) out_[n + size_t(b)] = uint8_t(sum >> (8 * b));
  size_ = n + 4;
  return true;
}

}  // namespace autogdm
