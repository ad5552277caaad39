#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "autogdm/formats/json_file.hpp"

namespace autogdm {

// The gas-tensor and wind-field file format (docs/format.md): one HDF5 file per field, frames
// (t, z, y, x[, 3]) float32 in tiles of up to 64 x 64 x 32 cells (tiles of zeros not stored),
// byte shuffle + zstd (filter 32015) + Fletcher-32, with the grid and occupancy so a file stands
// on its own.

inline constexpr int kFieldFormatMajor = 1;
inline constexpr int kFieldFormatMinor = 0;
inline constexpr unsigned kZstdFilterId = 32015;

enum class FieldKind { kWind, kGas };
std::string field_format_name(FieldKind kind);  // "autogdm.wind" / "autogdm.gas"

enum CellState : uint8_t { kCellFree = 0, kCellSolid = 1, kCellOutlet = 2 };

// A regular grid of cubic cells. Cell (i, j, k) covers origin + [i, i+1] x [j, j+1] x [k, k+1]
// cells; values sit at cell centres. Arrays are stored z-major: index = (k * ny + j) * nx + i.
struct Grid3 {
  double cell = 0.1;
  std::array<double, 3> origin{0, 0, 0};  // x, y, z of the lower corner, metres
  int nx = 0, ny = 0, nz = 0;
  size_t cells() const { return size_t(nx) * size_t(ny) * size_t(nz); }
  size_t index(int i, int j, int k) const { return (size_t(k) * ny + j) * nx + i; }
  // Calls f(n) for the index of each of the up to six cells sharing a face with cell c.
  template <class F>
  void for_each_face_neighbour(size_t c, F&& f) const {
    int i = int(c % size_t(nx)), j = int(c / size_t(nx) % size_t(ny)),
        k = int(c / size_t(nx) / size_t(ny));
    if (i > 0) f(c - 1);
    if (i + 1 < nx) f(c + 1);
    if (j > 0) f(c - size_t(nx));
    if (j + 1 < ny) f(c + size_t(nx));
    if (k > 0) f(c - size_t(nx) * size_t(ny));
    if (k + 1 < nz) f(c + size_t(nx) * size_t(ny));
  }
  bool operator==(const Grid3&) const = default;
};

struct GasSource {
  std::string shape = "point";          // point, sphere or box
  std::array<double, 3> position{};     // centre, metres
  std::array<double, 3> size{0, 0, 0};  // sphere: radius in size[0]; box: edge lengths
};

struct FieldMetadata {
  FieldKind kind = FieldKind::kGas;
  Grid3 grid;
  std::vector<uint8_t> occupancy;    // CellState per cell, grid order
  std::string gas;                   // gas files: the gas's name
  std::vector<GasSource> sources;    // gas files
  Json release = Json::object();     // gas files: release parameters
  Json provenance = Json::object();  // resolved options of every stage, tool and solver versions
  int components() const { return kind == FieldKind::kWind ? 3 : 1; }
  size_t frame_values() const { return grid.cells() * size_t(components()); }
};

// True once a FieldWriter could not close its file (a write failed: disk full, I/O error). HDF5
// then still holds the file and its own shutdown at exit would crash on it (seen with ENOSPC:
// SIGSEGV in H5F__close_cb), so a tool that ends after such an error leaves through
// exit_without_hdf5_shutdown() instead of returning from main.
bool hdf5_writer_left_open();
// Flushes stdio and ends the process with `status` without running exit handlers (HDF5's).
[[noreturn]] void exit_without_hdf5_shutdown(int status);

// Registers the zstd filter with HDF5 from libzstd (once per process); no plugin path needed.
void register_zstd_filter();

// Streams frames into a new file. Memory stays at one frame whatever the number of frames. The
// file is written under a temporary name and renamed onto `path` by finish(), so an unfinished
// file is never seen under the real name; the destructor removes an unfinished temporary.
class FieldWriter {
 public:
  FieldWriter(std::filesystem::path path, FieldMetadata metadata, int zstd_level = 3);
  FieldWriter(const FieldWriter&) = delete;
  FieldWriter& operator=(const FieldWriter&) = delete;
  ~FieldWriter();

  // values: frame_values() floats, (z, y, x[, component]) order. NaN or inf is refused.
  void append_frame(double time_s, std::span<const float> values);
  void finish();  // also writes the XDMF sidecar (path with .xdmf)
  size_t frames() const { return frames_; }

 private:
  struct Handles;
  std::filesystem::path path_, temp_;
  FieldMetadata meta_;
  std::unique_ptr<Handles> h_;
  size_t frames_ = 0;
  std::vector<double> times_;
  bool finished_ = false;
};

// A FieldWriter fed from another thread: append_frame hands the frame over and returns, and a
// worker compresses and writes it while the caller computes the next one. At most one frame
// waits besides the one being written (append_frame blocks until the earlier one is taken), so
// memory stays bounded. Written frames' buffers come back through spare_buffer() for reuse. An
// error of a frame (e.g. NaN) is rethrown by the next append_frame or by finish(); the file then
// is never moved into place, as with FieldWriter. The caller must not use HDF5 itself while frames
// are being written: the library is not built thread-safe.
class QueuedFieldWriter {
 public:
  // background false: no worker; append_frame writes before it returns (one thread in all).
  QueuedFieldWriter(std::filesystem::path path, FieldMetadata metadata, int zstd_level = 3,
                    bool background = true);
  QueuedFieldWriter(const QueuedFieldWriter&) = delete;
  QueuedFieldWriter& operator=(const QueuedFieldWriter&) = delete;
  ~QueuedFieldWriter();

  void append_frame(double time_s, std::vector<float>&& values);
  // A written frame's buffer to fill next (any size, any content), or an empty vector.
  std::vector<float> spare_buffer();
  // Writes what is queued, then finishes the file (see FieldWriter::finish).
  void finish();
  size_t frames() const;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

struct DatasetStorage {
  std::string name;
  uint64_t raw_bytes = 0;
  uint64_t stored_bytes = 0;
};

// An opened, validated field file. Reads are safe from many threads.
class FieldFile {
 public:
  explicit FieldFile(const std::filesystem::path& path);
  ~FieldFile();
  FieldFile(const FieldFile&) = delete;
  FieldFile& operator=(const FieldFile&) = delete;

  const std::filesystem::path& path() const { return path_; }
  const FieldMetadata& meta() const { return meta_; }
  const std::vector<double>& times() const { return times_; }
  size_t frame_count() const { return times_.size(); }
  int format_minor() const { return minor_; }
  std::string field_dataset() const;  // "/concentration" or "/wind"

  // One whole frame, decompressed and checksum-verified; throws naming file, dataset and frame.
  std::vector<float> read_frame(size_t k) const;
  std::vector<DatasetStorage> storage() const;

 private:
  struct Handles;
  std::filesystem::path path_;
  FieldMetadata meta_;
  std::vector<double> times_;
  int minor_ = 0;
  std::unique_ptr<Handles> h_;
};

// Field files start with a check header (in HDF5's user block): their length and a CRC-32 of the
// rest, verified before HDF5 reads anything. After editing a file in place on purpose (h5py,
// h5repack -u), this rewrites the header to match; the reader then accepts it again.
void restamp_field_check(const std::filesystem::path& path);

// Writes `path` with .xdmf: a temporal collection ParaView opens as a time series.
void write_xdmf_sidecar(const std::filesystem::path& h5_path, const FieldMetadata& meta,
                        const std::vector<double>& times);

}  // namespace autogdm
