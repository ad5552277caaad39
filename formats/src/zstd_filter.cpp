#include "zstd_filter.hpp"

#include <hdf5.h>
#include <zstd.h>

#include <cstdlib>

namespace autogdm {
namespace {

size_t zstd_filter(unsigned flags, size_t cd_nelmts, const unsigned cd_values[], size_t nbytes,
                   size_t* buf_size, void** buf) {
  if (flags & H5Z_FLAG_REVERSE) {
    unsigned long long size = ZSTD_getFrameContentSize(*buf, nbytes);
    if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN) return 0;
    void* out = std::malloc(size ? size : 1);
    if (!out) return 0;
    size_t n = ZSTD_decompress(out, size, *buf, nbytes);
    if (ZSTD_isError(n) || n != size) {
      std::free(out);
      return 0;
    }
    std::free(*buf);
    *buf = out;
    *buf_size = size;
    return n;
  }
  int level = cd_nelmts > 0 ? int(cd_values[0]) : 3;
  size_t bound = ZSTD_compressBound(nbytes);
  void* out = std::malloc(bound);
  if (!out) return 0;
  size_t n = ZSTD_compress(out, bound, *buf, nbytes, level);
  if (ZSTD_isError(n)) {
    std::free(out);
    return 0;
  }
  std::free(*buf);
  *buf = out;
  *buf_size = bound;
  return n;
}

const H5Z_class2_t kZstdClass = {
    H5Z_CLASS_T_VERS, H5Z_filter_t(32015), 1, 1, "zstd (autogdm)", nullptr, nullptr, zstd_filter};

}  // namespace

const void* zstd_filter_class() {
  return &kZstdClass;
}

}  // namespace autogdm
