#include "zstd_filter.hpp"

#include <hdf5.h>
#include <zstd.h>

#include <cstdlib>
#include <cstring>
#include <vector>

namespace autogdm {
namespace {

size_t zstd_filter(unsigned flags, size_t cd_nelmts, const unsigned cd_values[], size_t nbytes,
                   size_t* buf_size, void** buf) {
  if (flags & H5Z_FLAG_REVERSE) {
    unsigned long long size = ZSTD_getFrameContentSize(*buf, nbytes);
    if (size == ZSTD_CONTENTSIZE_ERROR || size == ZSTD_CONTENTSIZE_UNKNOWN) return 0;
    void* out = std::malloc(size ? size : 1);
    if (!out) return 0;
    thread_local ZSTD_DCtx* context = ZSTD_createDCtx();
    size_t n = ZSTD_decompressDCtx(context, out, size, *buf, nbytes);
    if (ZSTD_isError(n) || n != size) {
      std::free(out);
      return 0;
    }
    std::free(*buf);
    *buf = out;
    *buf_size = size;
    return n;
  }
  // Compress into a reused scratch buffer and hand HDF5 an exact-size copy: a fresh worst-case
  // buffer per chunk costs page faults that dominate writing sparse frames.
  int level = cd_nelmts > 0 ? int(cd_values[0]) : 3;
  thread_local std::vector<char> scratch;
  thread_local ZSTD_CCtx* context = ZSTD_createCCtx();
  scratch.resize(ZSTD_compressBound(nbytes));
  size_t n = ZSTD_compressCCtx(context, scratch.data(), scratch.size(), *buf, nbytes, level);
  if (ZSTD_isError(n)) return 0;
  void* out = std::malloc(n);
  if (!out) return 0;
  std::memcpy(out, scratch.data(), n);
  std::free(*buf);
  *buf = out;
  *buf_size = n;
  return n;
}

const H5Z_class2_t kZstdClass = {
    H5Z_CLASS_T_VERS, H5Z_filter_t(32015), 1, 1, "zstd (autogdm)", nullptr, nullptr, zstd_filter};

}  // namespace

const void* zstd_filter_class() {
  return &kZstdClass;
}

}  // namespace autogdm
