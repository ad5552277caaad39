#pragma once

namespace autogdm {

// The H5Z_class2_t of HDF5 filter 32015 (Zstandard), as the HDF5 Zstandard plugin and
// hdf5plugin.Zstd define it: a plain zstd frame per chunk, cd_values[0] = compression level.
// Shared by the library (registered in-process) and the libh5zstd.so HDF5 plugin.
const void* zstd_filter_class();

}  // namespace autogdm
