#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace autogdm {

// The write half of the field files' filter pipeline, byte shuffle (4-byte elements) -> zstd
// (filter 32015) -> Fletcher-32, done in one place so a frame's chunk can go to the file with
// H5Dwrite_chunk: one pass over the values (all-zero blocks skipped, as sparse gas frames are
// mostly zeros) instead of HDF5's copy, shuffle and fresh buffers per chunk. The bytes are
// exactly what HDF5's own filters would store, so any HDF5 reader (h5py with hdf5plugin,
// ParaView) decodes them through its usual pipeline, which also checks the Fletcher-32 sum.
class ChunkEncoder {
 public:
  ChunkEncoder();
  ~ChunkEncoder();
  ChunkEncoder(const ChunkEncoder&) = delete;
  ChunkEncoder& operator=(const ChunkEncoder&) = delete;

  // Encodes `count` floats. Returns false, encoding nothing, when a value is NaN or infinite (the
  // caller finds and names it). (Tiles of zeros are skipped by the writer before they get here.)
  bool encode(const float* values, size_t count, int level);
  const uint8_t* data() const { return out_.data(); }
  size_t size() const { return size_; }

 private:
  std::vector<uint8_t> shuffled_, out_;  // kept at their largest size: no refill per chunk
  size_t size_ = 0;
  void* context_;
};

// HDF5's Fletcher-32 over bytes, 16-bit words taken big-end first (H5_checksum_fletcher32).
uint32_t hdf5_fletcher32(const uint8_t* data, size_t length);

}  // namespace autogdm
