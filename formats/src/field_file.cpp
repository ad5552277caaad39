#include "autogdm/formats/field_file.hpp"

#include <fcntl.h>
#include <hdf5.h>
#include <malloc.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>
#include <zlib.h>

#include <atomic>
#include <bit>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <iostream>
#include <mutex>
#include <thread>

#include "autogdm/formats/atomic_file.hpp"
#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"
#include "autogdm/formats/temp_files.hpp"
#include "chunk_encoder.hpp"
#include "zstd_filter.hpp"

namespace autogdm {
namespace fs = std::filesystem;
namespace {

// The innermost messages of HDF5's error stack, then cleared.
std::string hdf5_error_text() {
  std::vector<std::string> messages;
  H5Ewalk2(
      H5E_DEFAULT, H5E_WALK_UPWARD,
      [](unsigned, const H5E_error2_t* e, void* data) -> herr_t {
        auto* list = static_cast<std::vector<std::string>*>(data);
        if (e->desc && *e->desc) list->push_back(e->desc);
        return 0;
      },
      &messages);
  H5Eclear2(H5E_DEFAULT);
  std::string text;
  for (size_t i = 0; i < messages.size() && i < 3; ++i) text += (i ? "; " : "") + messages[i];
  return text.empty() ? "unknown HDF5 error" : text;
}

// Owns an HDF5 identifier.
class Hid {
 public:
  Hid() = default;
  Hid(hid_t id, herr_t (*close)(hid_t)) : id_(id), close_(close) {}
  Hid(Hid&& o) noexcept : id_(o.id_), close_(o.close_) { o.id_ = -1; }
  Hid& operator=(Hid&& o) noexcept {
    reset();
    id_ = o.id_;
    close_ = o.close_;
    o.id_ = -1;
    return *this;
  }
  ~Hid() { reset(); }
  void reset() {
    if (id_ >= 0 && close_) close_(id_);
    id_ = -1;
  }
  hid_t get() const { return id_; }
  bool valid() const { return id_ >= 0; }

 private:
  hid_t id_ = -1;
  herr_t (*close_)(hid_t) = nullptr;
};

Hid check(hid_t id, herr_t (*close)(hid_t), const std::string& what) {
  if (id < 0) throw Error(what + ": " + hdf5_error_text());
  return Hid(id, close);
}

void check_status(herr_t status, const std::string& what) {
  if (status < 0) throw Error(what + ": " + hdf5_error_text());
}

Hid space(const std::vector<hsize_t>& dims, const std::vector<hsize_t>* max = nullptr) {
  return check(H5Screate_simple(int(dims.size()), dims.data(), max ? max->data() : nullptr),
               H5Sclose, "HDF5 dataspace");
}

void write_string_attr(hid_t object, const std::string& name, const std::string& value) {
  Hid type = check(H5Tcopy(H5T_C_S1), H5Tclose, "string type");
  H5Tset_size(type.get(), H5T_VARIABLE);
  H5Tset_cset(type.get(), H5T_CSET_UTF8);
  Hid scalar = check(H5Screate(H5S_SCALAR), H5Sclose, "scalar space");
  Hid attr =
      check(H5Acreate2(object, name.c_str(), type.get(), scalar.get(), H5P_DEFAULT, H5P_DEFAULT),
            H5Aclose, "attribute " + name);
  const char* text = value.c_str();
  check_status(H5Awrite(attr.get(), type.get(), &text), "attribute " + name);
}

template <class T>
void write_array_attr(hid_t object, const std::string& name, const std::vector<T>& values,
                      hid_t type) {
  Hid s = space({hsize_t(values.size())});
  Hid attr = check(H5Acreate2(object, name.c_str(), type, s.get(), H5P_DEFAULT, H5P_DEFAULT),
                   H5Aclose, "attribute " + name);
  check_status(H5Awrite(attr.get(), type, values.data()), "attribute " + name);
}

bool has_attr(hid_t object, const std::string& name) {
  return H5Aexists(object, name.c_str()) > 0;
}

std::string read_string_attr(hid_t object, const std::string& name, const std::string& where) {
  if (!has_attr(object, name)) throw Error(where + ": missing attribute '" + name + "'");
  Hid attr =
      check(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, where + ": attribute " + name);
  Hid type = check(H5Aget_type(attr.get()), H5Tclose, where + ": attribute " + name);
  if (H5Tget_class(type.get()) != H5T_STRING)
    throw Error(where + ": attribute '" + name + "' is not a string");
  if (H5Tis_variable_str(type.get()) > 0) {
    Hid memtype = check(H5Tcopy(H5T_C_S1), H5Tclose, "string type");
    H5Tset_size(memtype.get(), H5T_VARIABLE);
    H5Tset_cset(memtype.get(), H5Tget_cset(type.get()));
    char* text = nullptr;
    check_status(H5Aread(attr.get(), memtype.get(), &text), where + ": attribute " + name);
    std::string value = text ? text : "";
    Hid s = check(H5Aget_space(attr.get()), H5Sclose, "space");
    H5Dvlen_reclaim(memtype.get(), s.get(), H5P_DEFAULT, &text);
    return value;
  }
  size_t size = H5Tget_size(type.get());
  std::string value(size, '\0');
  check_status(H5Aread(attr.get(), type.get(), value.data()), where + ": attribute " + name);
  return value.substr(0, std::strlen(value.c_str()));
}

template <class T>
std::vector<T> read_array_attr(hid_t object, const std::string& name, hid_t memtype,
                               const std::string& where) {
  if (!has_attr(object, name)) throw Error(where + ": missing attribute '" + name + "'");
  Hid attr =
      check(H5Aopen(object, name.c_str(), H5P_DEFAULT), H5Aclose, where + ": attribute " + name);
  Hid s = check(H5Aget_space(attr.get()), H5Sclose, "space");
  hssize_t n = H5Sget_simple_extent_npoints(s.get());
  std::vector<T> values(size_t(std::max<hssize_t>(n, 0)));
  check_status(H5Aread(attr.get(), memtype, values.data()), where + ": attribute " + name);
  return values;
}

std::vector<hsize_t> dataset_dims(hid_t dataset) {
  Hid s = check(H5Dget_space(dataset), H5Sclose, "space");
  int rank = H5Sget_simple_extent_ndims(s.get());
  std::vector<hsize_t> dims(size_t(std::max(rank, 0)));
  H5Sget_simple_extent_dims(s.get(), dims.data(), nullptr);
  return dims;
}

std::string dims_text(const std::vector<hsize_t>& dims) {
  std::string text;
  for (size_t i = 0; i < dims.size(); ++i) text += (i ? " x " : "") + std::to_string(dims[i]);
  return text;
}

// Frames are stored in tiles of at most 64 x 64 cells in plan and 32 planes, (1, cz, cy, cx[, 3]):
// a gas frame is mostly zeros, and a tile of zeros is not stored at all (HDF5 reads it as the
// fill value, 0). Tile sides split each axis evenly, so edge tiles waste little. Measured on a
// 0.05 m grid (bench-disperse, 100/s): a frame written in 4.2-4.7 ms instead of 6.0 as one
// chunk; on a 0.1 m dataset environment the file is 0.5 % smaller (tiles of 32 x 32 x 16: 4 %
// larger).
std::array<hsize_t, 3> tile_shape(const Grid3& g) {
  auto side = [](int cells, int target) {
    int parts = (cells + target - 1) / target;
    return hsize_t((cells + parts - 1) / parts);
  };
  return {side(g.nz, 32), side(g.ny, 64), side(g.nx, 64)};
}

// Dataset properties without the creation and modification times HDF5 stores in object headers
// by default: the same data then gives the same file, byte for byte.
Hid untimed_dcpl(const char* what) {
  Hid dcpl = check(H5Pcreate(H5P_DATASET_CREATE), H5Pclose, what);
  check_status(H5Pset_obj_track_times(dcpl.get(), false), what);
  return dcpl;
}

Hid compressed_dcpl(const std::vector<hsize_t>& chunk, int level) {
  Hid dcpl = untimed_dcpl("dataset properties");
  check_status(H5Pset_chunk(dcpl.get(), int(chunk.size()), chunk.data()), "chunking");
  check_status(H5Pset_shuffle(dcpl.get()), "shuffle filter");
  unsigned cd[1] = {unsigned(level)};
  check_status(H5Pset_filter(dcpl.get(), kZstdFilterId, H5Z_FLAG_MANDATORY, 1, cd), "zstd filter");
  check_status(H5Pset_fletcher32(dcpl.get()), "Fletcher-32 filter");
  H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_NEVER);
  return dcpl;
}

void validate(const FieldMetadata& m, const std::string& where) {
  const Grid3& g = m.grid;
  if (g.nx <= 0 || g.ny <= 0 || g.nz <= 0) throw Error(where + ": grid shape must be positive");
  if (!(g.cell > 0) || !std::isfinite(g.cell)) throw Error(where + ": cell size must be positive");
  if (m.occupancy.size() != g.cells()) {
    throw Error(where + ": occupancy has " + std::to_string(m.occupancy.size()) +
                " cells, the grid " + std::to_string(g.cells()));
  }
  for (uint8_t v : m.occupancy) {
    if (v > kCellOutlet)
      throw Error(where + ": occupancy value " + std::to_string(v) + " is not 0, 1 or 2");
  }
}

}  // namespace

std::string field_format_name(FieldKind kind) {
  return kind == FieldKind::kWind ? "autogdm.wind" : "autogdm.gas";
}

void register_zstd_filter() {
  static std::once_flag once;
  std::call_once(once, [] {
    H5Eset_auto2(H5E_DEFAULT, nullptr, nullptr);  // errors become exceptions with their text
    // HDF5 allocates a fresh buffer per chunk; with glibc's defaults every frame-sized buffer is
    // a new mmap, and page faults then took more time than compressing (measured: 2-3x slower
    // writes). Keep such buffers on the heap instead.
    mallopt(M_MMAP_THRESHOLD, 64 << 20);
    mallopt(M_TRIM_THRESHOLD, 256 << 20);
    if (H5Zfilter_avail(kZstdFilterId) > 0) return;
    if (H5Zregister(zstd_filter_class()) < 0)
      throw Error("cannot register the zstd HDF5 filter: " + hdf5_error_text());
  });
}

// ---------------------------------------------------------------------------------------------
struct FieldWriter::Handles {
  Hid file, field, time;
  ChunkEncoder encoder;
  std::array<hsize_t, 3> tile{1, 1, 1};  // cz, cy, cx
  std::vector<float> gathered;           // one tile, edge tiles padded with zeros
  std::vector<uint8_t> encoded;          // a frame's stored tiles, back to back
  struct StoredTile {
    std::array<hsize_t, 3> offset;  // z, y, x
    size_t at, size;                // in `encoded`
  };
  std::vector<StoredTile> stored;
  int level = 3;
};

namespace {
// The check header in the file's HDF5 user block (the first kCheckHeaderBytes, which HDF5 leaves
// to the application): the file's length and the CRC-32 of everything after the header. HDF5
// itself checks only some of its metadata, and damaged metadata can make it loop forever (the
// fuzzer found a flipped byte in a string attribute's global heap that did), so a reader checks
// the whole file before HDF5 parses any of it. Files of earlier versions start with the HDF5
// signature instead and are read unchecked.
constexpr size_t kCheckHeaderBytes = 512;
constexpr char kCheckMagic[] = "autogdm-field-check 1\n";
constexpr unsigned char kHdf5Signature[8] = {0x89, 'H', 'D', 'F', '\r', '\n', 0x1a, '\n'};

// CRC-32 of the file from `offset` to its end, and the file's length.
std::pair<uint32_t, uint64_t> file_crc(int fd, uint64_t offset, const std::string& where) {
  std::vector<unsigned char> buffer(1 << 20);
  uLong crc = crc32(0, nullptr, 0);
  uint64_t at = offset;
  for (;;) {
    ssize_t n = pread(fd, buffer.data(), buffer.size(), off_t(at));
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) throw Error(where + ": cannot read: " + std::strerror(errno));
    if (n == 0) break;
    crc = crc32(crc, buffer.data(), uInt(n));
    at += uint64_t(n);
  }
  return {uint32_t(crc), at};
}

void write_check_header(const fs::path& path, const std::string& where) {
  int fd = open(path.c_str(), O_RDWR | O_CLOEXEC);
  if (fd < 0)
    throw Error(where + ": cannot reopen to write its check header: " + std::strerror(errno));
  auto [crc, length] = file_crc(fd, kCheckHeaderBytes, where);
  char header[kCheckHeaderBytes] = {};
  std::snprintf(header, sizeof header, "%scrc32 %08x\nbytes %llu\n", kCheckMagic, crc,
                (unsigned long long)length);
  ssize_t n = pwrite(fd, header, sizeof header, 0);
  int saved = errno;
  if (close(fd) != 0 && n == ssize_t(sizeof header)) n = -1, saved = errno;
  if (n != ssize_t(sizeof header))
    throw Error(where + ": cannot write its check header: " + std::strerror(saved));
}

// Throws naming the file unless it is whole: its check header matches its length and CRC-32 (or
// it is an earlier version's file, which has none).
void verify_check_header(const fs::path& path, const std::string& where) {
  int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(where + ": cannot open: " + std::strerror(errno));
  struct Closer {
    int fd;
    ~Closer() { close(fd); }
  } closer{fd};
  char header[kCheckHeaderBytes + 1] = {};
  ssize_t n = pread(fd, header, kCheckHeaderBytes, 0);
  if (n >= 8 && std::memcmp(header, kHdf5Signature, 8) == 0) return;  // an earlier version's file
  const char* accept = std::getenv("AUTOGDM_ACCEPT_CHANGED_INPUTS");
  bool unchecked = accept && std::string(accept) == "1";
  if (n < ssize_t(kCheckHeaderBytes) ||
      std::memcmp(header, kCheckMagic, sizeof kCheckMagic - 1) != 0) {
    throw Error(where + ": not an HDF5 file, nor an autogdm field file with a check header " +
                "(damaged, or another kind of file)");
  }
  if (unchecked) return;  // edited on purpose: read as it is
  unsigned crc = 0;
  unsigned long long length = 0;
  if (std::sscanf(header + sizeof kCheckMagic - 1, "crc32 %8x\nbytes %llu\n", &crc, &length) != 2)
    throw Error(where + ": its check header is damaged");
  auto [actual_crc, actual_length] = file_crc(fd, kCheckHeaderBytes, where);
  if (actual_length != length) {
    throw Error(where + ": the file is " + std::to_string(actual_length) +
                " bytes, its header says " + std::to_string(length) +
                (actual_length < length ? " (truncated)" : " (damaged)"));
  }
  if (actual_crc != crc)
    throw Error(where + ": checksum error: the file is damaged or was changed after autogdm " +
                "wrote it (its CRC-32 does not match its check header; a file edited on purpose " +
                "reads with AUTOGDM_ACCEPT_CHANGED_INPUTS=1)");
}
}  // namespace

void restamp_field_check(const fs::path& path) {
  const std::string where = path.string();
  char first[8] = {};
  int fd = open(path.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) throw Error(where + ": cannot open: " + std::strerror(errno));
  ssize_t n = pread(fd, first, sizeof first, 0);
  close(fd);
  if (n == 8 && std::memcmp(first, kHdf5Signature, 8) == 0)
    throw Error(where + ": has no check header to rewrite (an earlier version's file)");
  write_check_header(path, where);
}

FieldWriter::FieldWriter(fs::path path, FieldMetadata metadata, int zstd_level)
    : path_(std::move(path)), meta_(std::move(metadata)), h_(std::make_unique<Handles>()) {
  register_zstd_filter();
  validate(meta_, path_.string());
  sweep_stale_temporaries(path_);
  temp_ = path_;
  temp_ += ".tmp-" + std::to_string(::getpid());
  const Grid3& g = meta_.grid;
  const std::string where = path_.string();
  Hid fcpl = check(H5Pcreate(H5P_FILE_CREATE), H5Pclose, "file creation properties");
  check_status(H5Pset_userblock(fcpl.get(), kCheckHeaderBytes), "user block");
  check_status(H5Pset_obj_track_times(fcpl.get(), false), "root group times");
  h_->file = check(H5Fcreate(temp_.c_str(), H5F_ACC_TRUNC, fcpl.get(), H5P_DEFAULT), H5Fclose,
                   temp_.string() + ": cannot create HDF5 file");
  track_temporary(temp_);  // (once it exists: a failed create leaves no slot taken)
  hid_t root = h_->file.get();
  write_string_attr(root, "format", field_format_name(meta_.kind));
  write_array_attr<int32_t>(root, "format_version", {kFieldFormatMajor, kFieldFormatMinor},
                            H5T_NATIVE_INT32);
  write_array_attr<double>(root, "grid_cell_size", {g.cell}, H5T_NATIVE_DOUBLE);
  write_array_attr<double>(root, "grid_origin_xyz", {g.origin[0], g.origin[1], g.origin[2]},
                           H5T_NATIVE_DOUBLE);
  write_array_attr<int64_t>(root, "grid_shape_zyx", {g.nz, g.ny, g.nx}, H5T_NATIVE_INT64);
  write_string_attr(root, "provenance", meta_.provenance.dump());
  if (meta_.kind == FieldKind::kGas) {
    write_string_attr(root, "gas", meta_.gas);
    Json sources = Json::array();
    for (const GasSource& s : meta_.sources) {
      sources.push_back({{"shape", s.shape}, {"position", s.position}, {"size", s.size}});
    }
    write_string_attr(root, "sources", sources.dump());
    write_string_attr(root, "release", meta_.release.dump());
  }

  // Occupancy and cell-centre coordinates, so the file stands alone (numpy, xarray, ParaView).
  {
    hsize_t depth =
        std::min<hsize_t>(hsize_t(g.nz), std::max<hsize_t>(1, (16u << 20) / (size_t(g.nx) * g.ny)));
    Hid dcpl = compressed_dcpl({depth, hsize_t(g.ny), hsize_t(g.nx)}, zstd_level);
    Hid s = space({hsize_t(g.nz), hsize_t(g.ny), hsize_t(g.nx)});
    Hid d = check(
        H5Dcreate2(root, "occupancy", H5T_STD_U8LE, s.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
        H5Dclose, where + ": /occupancy");
    write_string_attr(d.get(), "values", "0 free, 1 solid, 2 outlet");
    check_status(
        H5Dwrite(d.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT, meta_.occupancy.data()),
        where + ": /occupancy");
  }
  const char* axes[3] = {"x", "y", "z"};
  int counts[3] = {g.nx, g.ny, g.nz};
  for (int a = 0; a < 3; ++a) {
    std::vector<double> centres(static_cast<size_t>(counts[a]));
    for (int i = 0; i < counts[a]; ++i) centres[i] = g.origin[a] + (i + 0.5) * g.cell;
    Hid s = space({hsize_t(counts[a])});
    Hid dcpl = untimed_dcpl("axis properties");
    Hid d = check(
        H5Dcreate2(root, axes[a], H5T_IEEE_F64LE, s.get(), H5P_DEFAULT, dcpl.get(), H5P_DEFAULT),
        H5Dclose, where + ": /" + axes[a]);
    write_string_attr(d.get(), "units", "m");
    check_status(
        H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, centres.data()),
        axes[a]);
  }
  if (meta_.kind == FieldKind::kGas && !meta_.sources.empty()) {
    std::vector<double> positions;
    for (const GasSource& s : meta_.sources)
      positions.insert(positions.end(), s.position.begin(), s.position.end());
    Hid s = space({hsize_t(meta_.sources.size()), 3});
    Hid dcpl = untimed_dcpl("source properties");
    Hid d = check(H5Dcreate2(root, "source_positions", H5T_IEEE_F64LE, s.get(), H5P_DEFAULT,
                             dcpl.get(), H5P_DEFAULT),
                  H5Dclose, where + ": /source_positions");
    check_status(
        H5Dwrite(d.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, positions.data()),
        "/source_positions");
  }

  std::vector<hsize_t> dims = {0, hsize_t(g.nz), hsize_t(g.ny), hsize_t(g.nx)};
  h_->tile = tile_shape(g);
  h_->level = zstd_level;
  std::vector<hsize_t> chunk = {1, h_->tile[0], h_->tile[1], h_->tile[2]};
  if (meta_.kind == FieldKind::kWind) {
    dims.push_back(3);
    chunk.push_back(3);
  }
  std::vector<hsize_t> max = dims;
  max[0] = H5S_UNLIMITED;
  Hid field_space = space(dims, &max);
  Hid dcpl = compressed_dcpl(chunk, zstd_level);
  float zero = 0;  // what an unstored tile reads as
  check_status(H5Pset_fill_value(dcpl.get(), H5T_NATIVE_FLOAT, &zero), "fill value");
  check_status(H5Pset_fill_time(dcpl.get(), H5D_FILL_TIME_IFSET), "fill time");
  std::string name = meta_.kind == FieldKind::kWind ? "wind" : "concentration";
  h_->field = check(H5Dcreate2(root, name.c_str(), H5T_IEEE_F32LE, field_space.get(), H5P_DEFAULT,
                               dcpl.get(), H5P_DEFAULT),
                    H5Dclose, where + ": /" + name);
  write_string_attr(h_->field.get(), "units", meta_.kind == FieldKind::kWind ? "m/s" : "ppm");

  hsize_t time_dims[1] = {0}, time_max[1] = {H5S_UNLIMITED}, time_chunk[1] = {1024};
  Hid time_space = check(H5Screate_simple(1, time_dims, time_max), H5Sclose, "time space");
  Hid time_dcpl = untimed_dcpl("time properties");
  H5Pset_chunk(time_dcpl.get(), 1, time_chunk);
  H5Pset_fletcher32(time_dcpl.get());
  h_->time = check(H5Dcreate2(root, "time", H5T_IEEE_F64LE, time_space.get(), H5P_DEFAULT,
                              time_dcpl.get(), H5P_DEFAULT),
                   H5Dclose, where + ": /time");
  write_string_attr(h_->time.get(), "units", "s");
}

namespace {
std::atomic<bool> writer_left_open{false};

}  // namespace

bool hdf5_writer_left_open() {
  return writer_left_open.load();
}

void exit_without_hdf5_shutdown(int status) {
  std::cout.flush();
  std::cerr.flush();
  std::fflush(nullptr);
  std::_Exit(status);
}

FieldWriter::~FieldWriter() {
  if (!finished_) {
    // A file whose writes failed can stay open inside HDF5 although its handle was closed (its
    // state is then unusable: even H5Fget_name crashes on it); seen as a file count that does not
    // drop when the handles go.
    ssize_t before = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_FILE);
    h_.reset();
    ssize_t after = H5Fget_obj_count(H5F_OBJ_ALL, H5F_OBJ_FILE);
    if (before > 0 && after >= before) writer_left_open = true;
    std::error_code ignored;
    fs::remove(temp_, ignored);
  }
  untrack_temporary(temp_);
}

void FieldWriter::append_frame(double time_s, std::span<const float> values) {
  const std::string where = path_.string() + ": frame " + std::to_string(frames_);
  if (finished_) throw Error(where + ": the file is already finished");
  if (values.size() != meta_.frame_values()) {
    throw Error(where + " has " + std::to_string(values.size()) + " values, the grid needs " +
                std::to_string(meta_.frame_values()));
  }
  if (!std::isfinite(time_s) || (!times_.empty() && time_s <= times_.back())) {
    throw Error(where + ": time " + format_number(time_s) + " s is not after the previous frame's");
  }
  auto refuse_non_finite = [&] {
    for (size_t i = 0; i < values.size(); ++i) {
      if (std::isfinite(values[i])) continue;
      size_t cell = i / size_t(meta_.components());
      const Grid3& g = meta_.grid;
      throw Error(where + " (t = " + format_number(time_s) + " s): refusing to write " +
                  (std::isnan(values[i]) ? "NaN" : "inf") + " at cell (x " +
                  std::to_string(cell % g.nx) + ", y " + std::to_string(cell / g.nx % g.ny) +
                  ", z " + std::to_string(cell / g.nx / g.ny) + ")");
    }
  };
  const Grid3& g = meta_.grid;
  std::vector<hsize_t> dims = {frames_ + 1, hsize_t(g.nz), hsize_t(g.ny), hsize_t(g.nx)};
  std::vector<hsize_t> start = {frames_, 0, 0, 0};
  if (meta_.kind == FieldKind::kWind) {
    dims.push_back(3);
    start.push_back(0);
  }
  // Every tile of the frame is encoded first and stored as it is (all filters applied: mask 0),
  // so a frame with a NaN or inf is refused before anything of it is written; tiles of zeros are
  // not stored.
  const std::array<hsize_t, 3>& tile = h_->tile;
  size_t components = size_t(meta_.components());
  size_t tile_row = size_t(tile[2]) * components;
  h_->gathered.resize(size_t(tile[0] * tile[1]) * tile_row);
  h_->encoded.clear();
  h_->stored.clear();
  for (hsize_t z0 = 0; z0 < hsize_t(g.nz); z0 += tile[0]) {
    for (hsize_t y0 = 0; y0 < hsize_t(g.ny); y0 += tile[1]) {
      for (hsize_t x0 = 0; x0 < hsize_t(g.nx); x0 += tile[2]) {
        size_t row = size_t(std::min<hsize_t>(tile[2], hsize_t(g.nx) - x0)) * components;
        hsize_t z1 = std::min<hsize_t>(z0 + tile[0], hsize_t(g.nz));
        hsize_t y1 = std::min<hsize_t>(y0 + tile[1], hsize_t(g.ny));
        // Most tiles of a gas frame are zeros: looked at in place, not gathered (a NaN or inf
        // anywhere is not zero, so the encoder below finds it).
        bool zero = true;
        for (hsize_t z = z0; z < z1 && zero; ++z) {
          for (hsize_t y = y0; y < y1 && zero; ++y) {
            const float* in = values.data() + g.index(int(x0), int(y), int(z)) * components;
            uint32_t bits = 0;
            for (size_t i = 0; i < row; ++i) bits |= std::bit_cast<uint32_t>(in[i]);
            zero = bits == 0;
          }
        }
        if (zero) continue;
        float* out = h_->gathered.data();
        for (hsize_t z = z0; z < z0 + tile[0]; ++z) {
          for (hsize_t y = y0; y < y0 + tile[1]; ++y, out += tile_row) {
            if (z >= z1 || y >= y1) {
              std::fill(out, out + tile_row, 0.0f);
              continue;
            }
            const float* in = values.data() + g.index(int(x0), int(y), int(z)) * components;
            std::copy(in, in + row, out);
            std::fill(out + row, out + tile_row, 0.0f);
          }
        }
        if (!h_->encoder.encode(h_->gathered.data(), h_->gathered.size(), h_->level))
          refuse_non_finite();
        size_t at = h_->encoded.size();
        h_->encoded.insert(h_->encoded.end(), h_->encoder.data(),
                           h_->encoder.data() + h_->encoder.size());
        h_->stored.push_back({{z0, y0, x0}, at, h_->encoder.size()});
      }
    }
  }
  check_status(H5Dset_extent(h_->field.get(), dims.data()), where);
  for (const Handles::StoredTile& stored : h_->stored) {
    std::vector<hsize_t> offset = start;
    std::copy(stored.offset.begin(), stored.offset.end(), offset.begin() + 1);
    check_status(H5Dwrite_chunk(h_->field.get(), H5P_DEFAULT, 0, offset.data(), stored.size,
                                h_->encoded.data() + stored.at),
                 where);
  }

  hsize_t n = frames_ + 1, at = frames_, one = 1;
  check_status(H5Dset_extent(h_->time.get(), &n), where);
  Hid time_space = check(H5Dget_space(h_->time.get()), H5Sclose, where);
  H5Sselect_hyperslab(time_space.get(), H5S_SELECT_SET, &at, nullptr, &one, nullptr);
  Hid time_memory = space({1});
  check_status(H5Dwrite(h_->time.get(), H5T_NATIVE_DOUBLE, time_memory.get(), time_space.get(),
                        H5P_DEFAULT, &time_s),
               where);
  times_.push_back(time_s);
  ++frames_;
}

void FieldWriter::finish() {
  if (finished_) return;
  if (frames_ == 0) throw Error(path_.string() + ": no frames were written");
  write_array_attr<int64_t>(h_->file.get(), "frames", {int64_t(frames_)}, H5T_NATIVE_INT64);
  h_->time.reset();
  h_->field.reset();
  check_status(H5Fflush(h_->file.get(), H5F_SCOPE_GLOBAL), path_.string() + ": flush");
  h_->file.reset();
  write_check_header(temp_, path_.string());
  fsync_file(temp_);  // its data on disk before its name is
  std::error_code ec;
  fs::rename(temp_, path_, ec);
  if (ec)
    throw Error(path_.string() + ": cannot move the finished file into place: " + ec.message());
  fsync_folder(path_.parent_path());
  untrack_temporary(temp_);
  finished_ = true;
  write_xdmf_sidecar(path_, meta_, times_);
}

// ---------------------------------------------------------------------------------------------
struct FieldFile::Handles {
  Hid file, field;
};

FieldFile::FieldFile(const fs::path& path) : path_(path), h_(std::make_unique<Handles>()) {
  register_zstd_filter();
  const std::string where = path.string();
  if (!fs::exists(path)) throw Error(where + ": file does not exist");
  require_regular_file(path);  // (a FIFO would hang the check header's open)
  verify_check_header(path, where);
  htri_t is_hdf5 = H5Fis_hdf5(path.c_str());
  if (is_hdf5 <= 0) {
    H5Eclear2(H5E_DEFAULT);
    throw Error(where + ": not an HDF5 file (expected an autogdm gas or wind file)");
  }
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  if (file < 0)
    throw Error(where +
                ": cannot open the HDF5 file (truncated or damaged?): " + hdf5_error_text());
  h_->file = Hid(file, H5Fclose);

  std::string format = has_attr(file, "format") ? read_string_attr(file, "format", where) : "";
  if (format.empty()) throw Error(where + ": not an autogdm field file (no 'format' attribute)");
  if (format == "autogdm.gas") {
    meta_.kind = FieldKind::kGas;
  } else if (format == "autogdm.wind") {
    meta_.kind = FieldKind::kWind;
  } else {
    throw Error(where + ": format is '" + format + "', expected autogdm.gas or autogdm.wind");
  }
  auto version = read_array_attr<int32_t>(file, "format_version", H5T_NATIVE_INT32, where);
  if (version.size() != 2) throw Error(where + ": 'format_version' must be [major, minor]");
  if (version[0] != kFieldFormatMajor) {
    throw Error(where + ": format version " + std::to_string(version[0]) + "." +
                std::to_string(version[1]) +
                (version[0] > kFieldFormatMajor ? " is newer than" : " is not one") +
                " this autogdm reads (" + std::to_string(kFieldFormatMajor) + ".x); " +
                (version[0] > kFieldFormatMajor ? "upgrade autogdm" : "rewrite the file"));
  }
  minor_ = version[1];

  auto cell = read_array_attr<double>(file, "grid_cell_size", H5T_NATIVE_DOUBLE, where);
  auto origin = read_array_attr<double>(file, "grid_origin_xyz", H5T_NATIVE_DOUBLE, where);
  auto shape = read_array_attr<int64_t>(file, "grid_shape_zyx", H5T_NATIVE_INT64, where);
  if (cell.size() != 1 || origin.size() != 3 || shape.size() != 3) {
    throw Error(where + ": grid attributes have the wrong length");
  }
  Grid3& g = meta_.grid;
  g.cell = cell[0];
  g.origin = {origin[0], origin[1], origin[2]};
  g.nz = int(shape[0]);
  g.ny = int(shape[1]);
  g.nx = int(shape[2]);
  if (g.nx <= 0 || g.ny <= 0 || g.nz <= 0 || !(g.cell > 0))
    throw Error(where + ": grid shape or cell size invalid");

  auto open_dataset = [&](const std::string& name) {
    if (H5Lexists(file, name.c_str(), H5P_DEFAULT) <= 0) {
      H5Eclear2(H5E_DEFAULT);
      throw Error(where + ": missing dataset /" + name);
    }
    return check(H5Dopen2(file, name.c_str(), H5P_DEFAULT), H5Dclose, where + ": /" + name);
  };
  std::vector<hsize_t> grid_dims = {hsize_t(g.nz), hsize_t(g.ny), hsize_t(g.nx)};
  {
    Hid occupancy = open_dataset("occupancy");
    if (dataset_dims(occupancy.get()) != grid_dims) {
      throw Error(where + ": shape mismatch: /occupancy is " +
                  dims_text(dataset_dims(occupancy.get())) + " but the grid is " +
                  dims_text(grid_dims) + " (z x y x x)");
    }
    meta_.occupancy.resize(g.cells());
    if (H5Dread(occupancy.get(), H5T_NATIVE_UINT8, H5S_ALL, H5S_ALL, H5P_DEFAULT,
                meta_.occupancy.data()) < 0) {
      throw Error(where + ": cannot read /occupancy (checksum error or damaged data): " +
                  hdf5_error_text());
    }
  }
  std::string field_name = meta_.kind == FieldKind::kWind ? "wind" : "concentration";
  h_->field = open_dataset(field_name);
  std::vector<hsize_t> dims = dataset_dims(h_->field.get());
  std::vector<hsize_t> expected = {0, hsize_t(g.nz), hsize_t(g.ny), hsize_t(g.nx)};
  if (meta_.kind == FieldKind::kWind) expected.push_back(3);
  if (!dims.empty()) expected[0] = dims[0];
  if (dims != expected) {
    throw Error(where + ": shape mismatch: /" + field_name + " is " + dims_text(dims) +
                ", expected " + dims_text(expected) + " (t x z x y x x" +
                (meta_.kind == FieldKind::kWind ? " x 3)" : ")") +
                " to match the grid and /occupancy");
  }
  Hid time = open_dataset("time");
  std::vector<hsize_t> time_dims = dataset_dims(time.get());
  if (time_dims.size() != 1 || time_dims[0] != dims[0]) {
    throw Error(where + ": /time has " + dims_text(time_dims) + " entries but /" + field_name +
                " has " + std::to_string(dims[0]) + " frames");
  }
  times_.resize(size_t(dims[0]));
  if (H5Dread(time.get(), H5T_NATIVE_DOUBLE, H5S_ALL, H5S_ALL, H5P_DEFAULT, times_.data()) < 0) {
    throw Error(where + ": cannot read /time: " + hdf5_error_text());
  }
  if (has_attr(file, "frames")) {
    auto frames = read_array_attr<int64_t>(file, "frames", H5T_NATIVE_INT64, where);
    if (frames.size() != 1 || frames[0] != int64_t(times_.size())) {
      throw Error(where + ": says it holds " + std::to_string(frames.empty() ? -1 : frames[0]) +
                  " frames but has " + std::to_string(times_.size()) + " (an unfinished write?)");
    }
  } else {
    throw Error(where + ": has no 'frames' attribute: the writer never finished it");
  }
  if (times_.empty()) throw Error(where + ": holds no frames");

  try {
    meta_.provenance = Json::parse(read_string_attr(file, "provenance", where));
    if (meta_.kind == FieldKind::kGas) {
      meta_.gas = read_string_attr(file, "gas", where);
      meta_.release = Json::parse(read_string_attr(file, "release", where));
      for (const Json& s : Json::parse(read_string_attr(file, "sources", where))) {
        GasSource source;
        source.shape = s.at("shape").get<std::string>();
        source.position = s.at("position").get<std::array<double, 3>>();
        source.size = s.at("size").get<std::array<double, 3>>();
        meta_.sources.push_back(source);
      }
    }
  } catch (const Json::exception& e) {
    throw Error(where + ": metadata attribute is not the expected JSON: " + e.what());
  }
}

FieldFile::~FieldFile() = default;

std::string FieldFile::field_dataset() const {
  return meta_.kind == FieldKind::kWind ? "/wind" : "/concentration";
}

std::vector<float> FieldFile::read_frame(size_t k) const {
  const Grid3& g = meta_.grid;
  std::string where =
      path_.string() + ": dataset " + field_dataset() + " frame " + std::to_string(k);
  if (k >= times_.size())
    throw Error(where + " does not exist (" + std::to_string(times_.size()) + " frames)");
  std::vector<hsize_t> start = {hsize_t(k), 0, 0, 0};
  std::vector<hsize_t> count = {1, hsize_t(g.nz), hsize_t(g.ny), hsize_t(g.nx)};
  if (meta_.kind == FieldKind::kWind) {
    start.push_back(0);
    count.push_back(3);
  }
  std::vector<float> values(meta_.frame_values());
  Hid file_space = check(H5Dget_space(h_->field.get()), H5Sclose, where);
  H5Sselect_hyperslab(file_space.get(), H5S_SELECT_SET, start.data(), nullptr, count.data(),
                      nullptr);
  Hid memory = space(count);
  if (H5Dread(h_->field.get(), H5T_NATIVE_FLOAT, memory.get(), file_space.get(), H5P_DEFAULT,
              values.data()) < 0) {
    std::string text = hdf5_error_text();
    bool checksum =
        text.find("checksum") != std::string::npos || text.find("Fletcher") != std::string::npos;
    throw Error(where + (checksum ? ": checksum error, the file is damaged (" : ": cannot read (") +
                text + ")");
  }
  return values;
}

std::vector<DatasetStorage> FieldFile::storage() const {
  std::vector<DatasetStorage> out;
  for (const char* name : {"concentration", "wind", "occupancy", "time"}) {
    if (H5Lexists(h_->file.get(), name, H5P_DEFAULT) <= 0) continue;
    Hid d = check(H5Dopen2(h_->file.get(), name, H5P_DEFAULT), H5Dclose, name);
    Hid type = check(H5Dget_type(d.get()), H5Tclose, name);
    uint64_t raw = H5Tget_size(type.get());
    for (hsize_t n : dataset_dims(d.get())) raw *= n;
    out.push_back({std::string("/") + name, raw, H5Dget_storage_size(d.get())});
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
void write_xdmf_sidecar(const fs::path& h5_path, const FieldMetadata& meta,
                        const std::vector<double>& times) {
  const Grid3& g = meta.grid;
  bool wind = meta.kind == FieldKind::kWind;
  std::string file = h5_path.filename().string();
  std::string cells =
      std::to_string(g.nz) + " " + std::to_string(g.ny) + " " + std::to_string(g.nx);
  std::string nodes =
      std::to_string(g.nz + 1) + " " + std::to_string(g.ny + 1) + " " + std::to_string(g.nx + 1);
  std::string all = std::to_string(times.size()) + " " + cells + (wind ? " 3" : "");
  std::string x;
  x += "<?xml version=\"1.0\" ?>\n<!-- ParaView: open this file; the HDF5 reader needs the zstd "
       "filter\n"
       "     (e.g. HDF5_PLUGIN_PATH set to hdf5plugin's plugin folder). -->\n";
  x += "<Xdmf Version=\"3.0\">\n <Domain>\n";
  x += "  <Grid Name=\"" + std::string(wind ? "wind" : "gas") +
       "\" GridType=\"Collection\" CollectionType=\"Temporal\">\n";
  for (size_t k = 0; k < times.size(); ++k) {
    x += "   <Grid Name=\"frame " + std::to_string(k) + "\" GridType=\"Uniform\">\n";
    x += "    <Time Value=\"" + format_number(times[k]) + "\"/>\n";
    x += "    <Topology TopologyType=\"3DCoRectMesh\" Dimensions=\"" + nodes + "\"/>\n";
    x += "    <Geometry GeometryType=\"ORIGIN_DXDYDZ\">\n";
    x += "     <DataItem Dimensions=\"3\" Format=\"XML\">" + format_number(g.origin[2]) + " " +
         format_number(g.origin[1]) + " " + format_number(g.origin[0]) + "</DataItem>\n";
    x += "     <DataItem Dimensions=\"3\" Format=\"XML\">" + format_number(g.cell) + " " +
         format_number(g.cell) + " " + format_number(g.cell) + "</DataItem>\n    </Geometry>\n";
    std::string rank = wind ? "5" : "4";
    std::string start = std::to_string(k) + " 0 0 0" + (wind ? " 0" : "");
    std::string stride = wind ? "1 1 1 1 1" : "1 1 1 1";
    std::string count = "1 " + cells + (wind ? " 3" : "");
    x += "    <Attribute Name=\"" + std::string(wind ? "wind" : "concentration") +
         "\" AttributeType=\"" + (wind ? "Vector" : "Scalar") + "\" Center=\"Cell\">\n";
    x += "     <DataItem ItemType=\"HyperSlab\" Dimensions=\"" + cells + (wind ? " 3" : "") +
         "\">\n";
    x += "      <DataItem Dimensions=\"3 " + rank + "\" Format=\"XML\">" + start + " " + stride +
         " " + count + "</DataItem>\n";
    x += "      <DataItem Dimensions=\"" + all +
         "\" NumberType=\"Float\" Precision=\"4\" Format=\"HDF\">" + file + ":/" +
         (wind ? "wind" : "concentration") + "</DataItem>\n     </DataItem>\n    </Attribute>\n";
    x += "    <Attribute Name=\"occupancy\" AttributeType=\"Scalar\" Center=\"Cell\">\n";
    x += "     <DataItem Dimensions=\"" + cells +
         "\" NumberType=\"UChar\" Precision=\"1\" Format=\"HDF\">" + file +
         ":/occupancy</DataItem>\n    </Attribute>\n   </Grid>\n";
  }
  x += "  </Grid>\n </Domain>\n</Xdmf>\n";
  fs::path sidecar = h5_path;
  sidecar.replace_extension(".xdmf");
  write_file_atomic(sidecar, x);
}

// ---------------------------------------------------------------------------------------------
struct QueuedFieldWriter::State {
  State(fs::path path, FieldMetadata metadata, int level)
      : writer(std::move(path), std::move(metadata), level) {}
  FieldWriter writer;
  std::mutex mutex;
  std::condition_variable changed;
  bool has_queued = false, writing = false, stop = false;
  double queued_time = 0;
  std::vector<float> queued;
  std::vector<std::vector<float>> spares;
  std::exception_ptr error;
  size_t written = 0;
  std::thread worker;

  void loop() {
    // Below the computing threads: the writer fills the moments they wait (a barrier, the end of
    // a step) instead of taking a core from one of them, which would hold up all at the next
    // barrier. Nice 19 still gets a share when the machine is busy, so it never starves; and
    // when a frame waits, the next append blocks, the computing threads sleep and it runs.
    setpriority(PRIO_PROCESS, pid_t(syscall(SYS_gettid)), 19);
    std::unique_lock lock(mutex);
    for (;;) {
      changed.wait(lock, [&] { return has_queued || stop; });
      if (!has_queued) return;
      std::vector<float> frame = std::move(queued);
      double time = queued_time;
      has_queued = false;
      writing = true;
      changed.notify_all();
      lock.unlock();
      std::exception_ptr failure;
      try {
        if (!error) writer.append_frame(time, frame);
      } catch (...) {
        failure = std::current_exception();
      }
      lock.lock();
      writing = false;
      if (failure && !error) error = failure;
      if (!failure) ++written;
      if (spares.size() < 2) spares.push_back(std::move(frame));
      changed.notify_all();
    }
  }

  // Waits until nothing is queued or being written; rethrows a frame's error.
  void drain(std::unique_lock<std::mutex>& lock) {
    changed.wait(lock, [&] { return !has_queued && !writing; });
    if (error) std::rethrow_exception(error);
  }
};

QueuedFieldWriter::QueuedFieldWriter(fs::path path, FieldMetadata metadata, int zstd_level,
                                     bool background)
    : state_(std::make_unique<State>(std::move(path), std::move(metadata), zstd_level)) {
  if (background) state_->worker = std::thread([s = state_.get()] { s->loop(); });
}

QueuedFieldWriter::~QueuedFieldWriter() {
  if (!state_->worker.joinable()) return;
  {
    std::lock_guard lock(state_->mutex);
    state_->stop = true;
    state_->has_queued = false;  // an unfinished file is dropped anyway
  }
  state_->changed.notify_all();
  state_->worker.join();
}

void QueuedFieldWriter::append_frame(double time_s, std::vector<float>&& values) {
  if (!state_->worker.joinable()) {
    state_->writer.append_frame(time_s, values);
    ++state_->written;
    if (state_->spares.size() < 2) state_->spares.push_back(std::move(values));
    return;
  }
  std::unique_lock lock(state_->mutex);
  state_->changed.wait(lock, [&] { return !state_->has_queued; });
  if (state_->error) std::rethrow_exception(state_->error);
  state_->queued = std::move(values);
  state_->queued_time = time_s;
  state_->has_queued = true;
  state_->changed.notify_all();
}

std::vector<float> QueuedFieldWriter::spare_buffer() {
  std::lock_guard lock(state_->mutex);
  if (state_->spares.empty()) return {};
  std::vector<float> buffer = std::move(state_->spares.back());
  state_->spares.pop_back();
  return buffer;
}

void QueuedFieldWriter::finish() {
  std::unique_lock lock(state_->mutex);
  state_->drain(lock);
  state_->writer.finish();
}

size_t QueuedFieldWriter::frames() const {
  std::lock_guard lock(state_->mutex);
  return state_->written;
}

}  // namespace autogdm
