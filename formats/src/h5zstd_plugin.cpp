// libh5zstd.so: the zstd filter as an HDF5 dynamic plugin, for other programs (h5py with
// Debian's hdf5plugin, h5dump, ParaView) to read autogdm files. scripts/setup.sh installs it into
// HDF5's default plugin folder; HDF5_PLUGIN_PATH works too.
#include <H5PLextern.h>
#include <hdf5.h>

#include "zstd_filter.hpp"

extern "C" H5PL_type_t H5PLget_plugin_type(void) {
  return H5PL_TYPE_FILTER;
}
extern "C" const void* H5PLget_plugin_info(void) {
  return autogdm::zstd_filter_class();
}
