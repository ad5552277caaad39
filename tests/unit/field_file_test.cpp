#include "autogdm/formats/field_file.hpp"

#include <gtest/gtest.h>
#include <hdf5.h>
#include <unistd.h>

#include <array>
#include <chrono>
#include <cmath>
#include <fstream>
#include <thread>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/field_sampler.hpp"
#include "test_support.hpp"

namespace autogdm {
namespace {

using test::error_of;
using test::has;

constexpr int kNx = 12, kNy = 9, kNz = 4, kNt = 5;

// The same exact-in-float32 pattern as tests/interop/h5py_roundtrip.py.
std::vector<float> pattern_frame(int t) {
  std::vector<float> v(size_t(kNx) * kNy * kNz);
  for (int z = 0; z < kNz; ++z)
    for (int y = 0; y < kNy; ++y)
      for (int x = 0; x < kNx; ++x) {
        float value = float((x * 7 + y * 13 + z * 29 + t * 31) % 1000) * 0.25f;
        v[(size_t(z) * kNy + y) * kNx + x] = (x + y) % 3 == 0 ? 0.0f : value;
      }
  return v;
}

FieldMetadata gas_meta() {
  FieldMetadata m;
  m.kind = FieldKind::kGas;
  m.grid = {0.1, {0, 0, 0}, kNx, kNy, kNz};
  m.occupancy.assign(m.grid.cells(), kCellFree);
  for (int z = 0; z < kNz; ++z)
    for (int y = 0; y < kNy; ++y)
      for (int x = 0; x < kNx; ++x) {
        if (y == 0) m.occupancy[m.grid.index(x, y, z)] = kCellSolid;
        if (x == kNx - 1) m.occupancy[m.grid.index(x, y, z)] = kCellOutlet;
      }
  m.gas = "ethanol";
  m.sources = {{"point", {0.5, 0.25, 0.15}, {0, 0, 0}}};
  m.release = {{"filaments_per_s", 100}};
  m.provenance = {{"tool", "test"}};
  return m;
}

// The bytes stored for the chunk at `offset`, as they are in the file (every filter applied).
std::vector<uint8_t> stored_chunk(hid_t data, std::array<hsize_t, 4> offset) {
  hsize_t size = 0;
  EXPECT_GE(H5Dget_chunk_storage_size(data, offset.data(), &size), 0);
  std::vector<uint8_t> bytes(size);
  uint32_t mask = 1;
  EXPECT_GE(H5Dread_chunk(data, H5P_DEFAULT, offset.data(), &mask, bytes.data()), 0);
  EXPECT_EQ(mask, 0u);
  return bytes;
}

void write_pattern(const std::filesystem::path& path) {
  FieldWriter writer(path, gas_meta());
  for (int t = 0; t < kNt; ++t) writer.append_frame(t, pattern_frame(t));
  writer.finish();
}

// Edits a finished file with the HDF5 C API, to make the damaged files a reader must refuse.
void edit(const std::filesystem::path& path, const std::function<void(hid_t)>& change) {
  register_zstd_filter();
  hid_t file = H5Fopen(path.c_str(), H5F_ACC_RDWR, H5P_DEFAULT);
  ASSERT_GE(file, 0);
  change(file);
  H5Fclose(file);
  restamp_field_check(path);  // edited on purpose: the deeper checks below are what is tested
}

void set_int_attr(hid_t object, const char* name, std::vector<int32_t> values) {
  H5Adelete(object, name);
  hsize_t n = values.size();
  hid_t space = H5Screate_simple(1, &n, nullptr);
  hid_t attr = H5Acreate2(object, name, H5T_NATIVE_INT32, space, H5P_DEFAULT, H5P_DEFAULT);
  H5Awrite(attr, H5T_NATIVE_INT32, values.data());
  H5Aclose(attr);
  H5Sclose(space);
}

}  // namespace

TEST(FieldFile, RoundTripsValuesAndMetadata) {
  test::TempDir dir;
  write_pattern(dir / "gas.h5");
  FieldFile file(dir / "gas.h5");
  EXPECT_EQ(file.meta().grid, gas_meta().grid);
  EXPECT_EQ(file.meta().occupancy, gas_meta().occupancy);
  EXPECT_EQ(file.frame_count(), size_t(kNt));
  EXPECT_EQ(file.times()[3], 3.0);
  for (int t = 0; t < kNt; ++t) EXPECT_EQ(file.read_frame(t), pattern_frame(t)) << t;
  EXPECT_EQ(file.meta().gas, "ethanol");
  ASSERT_EQ(file.meta().sources.size(), 1u);
  EXPECT_EQ(file.meta().sources[0].position[1], 0.25);
  EXPECT_EQ(file.meta().release["filaments_per_s"], 100);
  EXPECT_EQ(file.meta().provenance["tool"], "test");
  std::string xdmf = test::read_text(dir / "gas.xdmf");
  EXPECT_TRUE(has(xdmf, "CollectionType=\"Temporal\""));
  EXPECT_TRUE(has(xdmf, "gas.h5:/concentration"));
  EXPECT_TRUE(has(xdmf, "Dimensions=\"5 10 13\""));  // nodes z y x
  auto storage = file.storage();
  EXPECT_EQ(storage[0].name, "/concentration");
  EXPECT_EQ(storage[0].raw_bytes, uint64_t(kNt) * kNx * kNy * kNz * 4);
  EXPECT_LT(storage[0].stored_bytes, storage[0].raw_bytes);
}

// The same data written at another time gives the same file, byte for byte: HDF5's object
// creation and modification times are not stored (they have a 1 s resolution: 1.1 s apart).
TEST(FieldFile, SameDataGivesTheSameBytes) {
  test::TempDir dir;
  std::filesystem::create_directories(dir / "a");
  std::filesystem::create_directories(dir / "b");
  write_pattern(dir / "a" / "gas.h5");
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  write_pattern(dir / "b" / "gas.h5");
  EXPECT_EQ(test::read_text(dir / "a" / "gas.h5"), test::read_text(dir / "b" / "gas.h5"));
}

TEST(FieldFile, WindHasThreeComponents) {
  test::TempDir dir;
  FieldMetadata m = gas_meta();
  m.kind = FieldKind::kWind;
  std::vector<float> frame(m.frame_values());
  for (size_t i = 0; i < frame.size(); ++i) frame[i] = float(i % 3) - 1.0f;
  {
    FieldWriter writer(dir / "wind.h5", m);
    writer.append_frame(0, frame);
    writer.append_frame(2.5, frame);
    writer.finish();
  }
  FieldFile file(dir / "wind.h5");
  EXPECT_EQ(file.meta().kind, FieldKind::kWind);
  EXPECT_EQ(file.read_frame(1), frame);
  FieldSampler sampler(std::make_shared<FieldFile>(dir / "wind.h5"));
  auto w = sampler.wind(0.33, 0.41, 0.2, 1.0, TimeMode::kLinear);
  EXPECT_FLOAT_EQ(w[0], -1);
  EXPECT_FLOAT_EQ(w[1], 0);
  EXPECT_FLOAT_EQ(w[2], 1);
}

TEST(FieldFile, UnfinishedWriteLeavesNothingAndKeepsTheOldFile) {
  test::TempDir dir;
  write_pattern(dir / "gas.h5");
  std::string before = test::read_text(dir / "gas.h5");
  {
    FieldWriter writer(dir / "gas.h5", gas_meta());
    writer.append_frame(0, pattern_frame(1));
    // destroyed without finish(): an interrupted stage
  }
  EXPECT_EQ(test::read_text(dir / "gas.h5"), before);
  for (const auto& entry : std::filesystem::directory_iterator(dir.path())) {
    EXPECT_FALSE(has(entry.path().string(), ".tmp-")) << entry.path();
  }
  {
    FieldWriter writer(dir / "new.h5", gas_meta());
    writer.append_frame(0, pattern_frame(1));
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "new.h5"));
}

// Temporaries of killed writers (TARGET.tmp-PID of a process that is gone) are swept by the next
// writer of that file; a live process's temporary and other files stay.
TEST(FieldFile, NextWriterSweepsTemporariesOfDeadProcesses) {
  test::TempDir dir;
  std::ofstream(dir / "gas.h5.tmp-999999999") << "left by a killed run";
  std::string live = "gas.h5.tmp-" + std::to_string(getppid());
  std::ofstream(dir / live) << "a running writer's";
  std::ofstream(dir / "gas.h5.tmp-notes") << "not a temporary of ours";
  write_pattern(dir / "gas.h5");
  EXPECT_FALSE(std::filesystem::exists(dir / "gas.h5.tmp-999999999"));
  EXPECT_TRUE(std::filesystem::exists(dir / live));
  EXPECT_TRUE(std::filesystem::exists(dir / "gas.h5.tmp-notes"));
  EXPECT_EQ(FieldFile(dir / "gas.h5").frame_count(), size_t(kNt));
}

TEST(FieldFile, RefusesNanInfAndBadFrames) {
  test::TempDir dir;
  FieldWriter writer(dir / "gas.h5", gas_meta());
  std::vector<float> frame = pattern_frame(0);
  frame[gas_meta().grid.index(3, 2, 1)] = std::nanf("");
  std::string message = error_of([&] { writer.append_frame(0, frame); });
  EXPECT_TRUE(has(message, "refusing to write NaN at cell (x 3, y 2, z 1)")) << message;
  frame[gas_meta().grid.index(3, 2, 1)] = INFINITY;
  EXPECT_TRUE(has(error_of([&] { writer.append_frame(0, frame); }), "inf"));
  EXPECT_TRUE(
      has(error_of([&] { writer.append_frame(0, std::vector<float>(7)); }), "has 7 values"));
  writer.append_frame(1, pattern_frame(0));
  EXPECT_TRUE(
      has(error_of([&] { writer.append_frame(1, pattern_frame(0)); }), "not after the previous"));
  FieldMetadata bad = gas_meta();
  bad.occupancy.pop_back();
  EXPECT_TRUE(has(error_of([&] { FieldWriter w(dir / "b.h5", bad); }), "occupancy has"));
}

TEST(FieldFile, RefusesFilesThatAreNotOurs) {
  test::TempDir dir;
  std::ofstream(dir / "text.h5") << "just text";
  EXPECT_TRUE(has(error_of([&] { FieldFile f(dir / "text.h5"); }), "text.h5: not an HDF5 file"));
  EXPECT_TRUE(has(error_of([&] { FieldFile f(dir / "none.h5"); }), "none.h5: file does not exist"));

  write_pattern(dir / "name.h5");
  edit(dir / "name.h5", [](hid_t f) {
    H5Adelete(f, "format");
    hid_t type = H5Tcopy(H5T_C_S1);
    H5Tset_size(type, 9);
    hid_t space = H5Screate(H5S_SCALAR);
    hid_t attr = H5Acreate2(f, "format", type, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attr, type, "netcdf4!!");
    H5Aclose(attr);
    H5Sclose(space);
    H5Tclose(type);
  });
  EXPECT_TRUE(has(error_of([&] { FieldFile f(dir / "name.h5"); }), "format is 'netcdf4!!'"));

  write_pattern(dir / "newer.h5");
  edit(dir / "newer.h5", [](hid_t f) { set_int_attr(f, "format_version", {2, 1}); });
  std::string newer = error_of([&] { FieldFile f(dir / "newer.h5"); });
  EXPECT_TRUE(has(newer, "format version 2.1 is newer than this autogdm reads (1.x)")) << newer;

  write_pattern(dir / "missing.h5");
  edit(dir / "missing.h5", [](hid_t f) { H5Ldelete(f, "concentration", H5P_DEFAULT); });
  EXPECT_TRUE(
      has(error_of([&] { FieldFile f(dir / "missing.h5"); }), "missing dataset /concentration"));

  write_pattern(dir / "shape.h5");
  edit(dir / "shape.h5", [](hid_t f) {
    H5Adelete(f, "grid_shape_zyx");
    int64_t shape[3] = {kNz, kNy + 1, kNx};
    hsize_t n = 3;
    hid_t space = H5Screate_simple(1, &n, nullptr);
    hid_t attr = H5Acreate2(f, "grid_shape_zyx", H5T_NATIVE_INT64, space, H5P_DEFAULT, H5P_DEFAULT);
    H5Awrite(attr, H5T_NATIVE_INT64, shape);
    H5Aclose(attr);
    H5Sclose(space);
  });
  EXPECT_TRUE(has(error_of([&] { FieldFile f(dir / "shape.h5"); }), "shape mismatch: /occupancy"));
}

TEST(FieldFile, TruncatedFileIsRefused) {
  test::TempDir dir;
  write_pattern(dir / "gas.h5");
  std::string bytes = test::read_text(dir / "gas.h5");
  std::ofstream(dir / "cut.h5", std::ios::binary) << bytes.substr(0, bytes.size() * 2 / 3);
  std::string message = error_of([&] {
    FieldFile f(dir / "cut.h5");
    for (size_t k = 0; k < f.frame_count(); ++k) f.read_frame(k);
  });
  EXPECT_TRUE(has(message, "cut.h5")) << message;
  EXPECT_NE(message, "no error");
}

TEST(FieldFile, FlippedByteInAChunkIsAChecksumErrorNamingTheFrame) {
  test::TempDir dir;
  write_pattern(dir / "gas.h5");
  haddr_t offset = 0;
  hsize_t size = 0;
  {
    register_zstd_filter();
    hid_t file = H5Fopen((dir / "gas.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    hid_t data = H5Dopen2(file, "concentration", H5P_DEFAULT);
    hid_t space = H5Dget_space(data);
    unsigned mask = 0;
    hsize_t chunk_offset[4];
    ASSERT_GE(H5Dget_chunk_info(data, space, 3, chunk_offset, &mask, &offset, &size), 0);
    EXPECT_EQ(chunk_offset[0], 3u);
    hid_t fcpl = H5Fget_create_plist(file);
    hsize_t user_block = 0;
    H5Pget_userblock(fcpl, &user_block);  // HDF5's addresses start after it
    EXPECT_EQ(user_block, 512u);
    offset += user_block;
    H5Pclose(fcpl);
    H5Sclose(space);
    H5Dclose(data);
    H5Fclose(file);
  }
  std::fstream f(dir / "gas.h5", std::ios::in | std::ios::out | std::ios::binary);
  f.seekg(std::streamoff(offset + size / 2));
  char c = 0;
  f.read(&c, 1);
  c = char(c ^ 0x10);
  f.seekp(std::streamoff(offset + size / 2));
  f.write(&c, 1);
  f.close();
  // The check header catches it before HDF5 reads anything...
  std::string whole = error_of([&] { FieldFile damaged(dir / "gas.h5"); });
  EXPECT_TRUE(has(whole, "gas.h5: checksum error: the file is damaged or was changed")) << whole;
  // ...and with the header rewritten (or AUTOGDM_ACCEPT_CHANGED_INPUTS=1), the frame's own
  // checksum still names the frame.
  restamp_field_check(dir / "gas.h5");
  FieldFile file(dir / "gas.h5");
  EXPECT_EQ(file.read_frame(2), pattern_frame(2));  // other frames are still fine
  std::string message = error_of([&] { file.read_frame(3); });
  EXPECT_TRUE(has(message, "dataset /concentration frame 3: checksum error")) << message;
}

// FieldWriter encodes chunks itself (shuffle, zstd, Fletcher-32) and stores them with
// H5Dwrite_chunk; the stored bytes must be exactly those HDF5's own filter pipeline writes for the
// same data and filters, or other readers could not rely on them.
TEST(FieldFile, StoredChunksAreWhatHdf5sOwnFiltersWrite) {
  test::TempDir dir;
  write_pattern(dir / "gas.h5");
  register_zstd_filter();
  auto raw_chunk = [](hid_t data, hsize_t frame) { return stored_chunk(data, {frame, 0, 0, 0}); };
  hid_t ours = H5Fopen((dir / "gas.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t our_data = H5Dopen2(ours, "concentration", H5P_DEFAULT);
  hid_t dcpl = H5Dget_create_plist(our_data);
  hid_t theirs = H5Fcreate((dir / "hdf5.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hsize_t dims[4] = {kNt, kNz, kNy, kNx};
  hid_t space = H5Screate_simple(4, dims, nullptr);
  hid_t their_data = H5Dcreate2(theirs, "c", H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  for (int t = 0; t < kNt; ++t) {
    hsize_t start[4] = {hsize_t(t), 0, 0, 0}, count[4] = {1, kNz, kNy, kNx};
    hid_t file_space = H5Dget_space(their_data);
    H5Sselect_hyperslab(file_space, H5S_SELECT_SET, start, nullptr, count, nullptr);
    hid_t memory = H5Screate_simple(4, count, nullptr);
    std::vector<float> frame = pattern_frame(t);
    ASSERT_GE(H5Dwrite(their_data, H5T_NATIVE_FLOAT, memory, file_space, H5P_DEFAULT, frame.data()),
              0);
    H5Sclose(memory);
    H5Sclose(file_space);
  }
  H5Fflush(theirs, H5F_SCOPE_GLOBAL);
  for (int t = 0; t < kNt; ++t) {
    std::vector<uint8_t> a = raw_chunk(our_data, hsize_t(t)), b = raw_chunk(their_data, hsize_t(t));
    EXPECT_GT(a.size(), 4u);
    EXPECT_EQ(a, b) << "frame " << t;
  }
  H5Dclose(their_data);
  H5Sclose(space);
  H5Fclose(theirs);
  H5Pclose(dcpl);
  H5Dclose(our_data);
  H5Fclose(ours);
}

// A large frame is stored in many tiles; a NaN in a late tile refuses the frame before any of
// it is written.
TEST(FieldFile, LargeFramesRoundTripAndANanLeavesNoPartFrame) {
  test::TempDir dir;
  FieldMetadata m;
  m.kind = FieldKind::kGas;
  m.grid = {0.05, {0, 0, 0}, 256, 256, 80};  // 21 MB a frame
  m.occupancy.assign(m.grid.cells(), kCellFree);
  m.gas = "ethanol";
  m.sources = {{"point", {1, 1, 1}, {0, 0, 0}}};
  auto frame_at = [&](int t) {
    std::vector<float> v(m.grid.cells(), 0.0f);
    for (size_t c = 0; c < v.size(); c += 97) v[c] = float((c / 97 + size_t(t)) % 500) * 0.5f;
    return v;
  };
  {
    FieldWriter writer(dir / "gas.h5", m);
    writer.append_frame(0, frame_at(0));
    std::vector<float> bad = frame_at(1);
    bad[m.grid.index(5, 6, 75)] = std::nanf("");
    std::string message = error_of([&] { writer.append_frame(1, bad); });
    EXPECT_TRUE(has(message, "NaN at cell (x 5, y 6, z 75)")) << message;
    writer.append_frame(1, frame_at(1));
    writer.finish();
  }
  FieldFile file(dir / "gas.h5");
  ASSERT_EQ(file.frame_count(), 2u);
  EXPECT_EQ(file.read_frame(0), frame_at(0));
  EXPECT_EQ(file.read_frame(1), frame_at(1));
}

// Frames are stored in tiles of at most 64 x 64 x 32 cells; a tile of zeros is not stored and
// reads as 0 (the fill value); every stored tile is byte for byte what HDF5's own filters store
// for the same values.
TEST(FieldFile, ZeroTilesAreNotStoredAndReadAsZero) {
  test::TempDir dir;
  FieldMetadata m = gas_meta();
  m.grid = {0.1, {0, 0, 0}, 140, 80, 40};  // tiles 47 x 40 x 20: 3 x 2 x 2, the last x tile short
  m.occupancy.assign(m.grid.cells(), kCellFree);
  auto frame_at = [&](int t) {
    std::vector<float> v(m.grid.cells(), 0.0f);
    if (t == 1) return v;          // no gas at all
    for (int z = 25; z < 28; ++z)  // a blob in the tile of x 94-139, y 40-79, z 20-39 only
      for (int y = 50; y < 55; ++y)
        for (int x = 130 + t; x < 140; ++x) v[m.grid.index(x, y, z)] = float(x * y + z + t) * 0.5f;
    return v;
  };
  {
    FieldWriter writer(dir / "gas.h5", m);
    for (int t = 0; t < 3; ++t) writer.append_frame(t, frame_at(t));
    writer.finish();
  }
  FieldFile file(dir / "gas.h5");
  for (int t = 0; t < 3; ++t) EXPECT_EQ(file.read_frame(size_t(t)), frame_at(t)) << "frame " << t;

  register_zstd_filter();
  hid_t h5 = H5Fopen((dir / "gas.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
  hid_t data = H5Dopen2(h5, "concentration", H5P_DEFAULT);
  hid_t dcpl = H5Dget_create_plist(data);
  hsize_t chunk[4] = {0, 0, 0, 0};
  ASSERT_EQ(H5Pget_chunk(dcpl, 4, chunk), 4);
  EXPECT_EQ(std::vector<hsize_t>(chunk, chunk + 4), (std::vector<hsize_t>{1, 20, 40, 47}));
  hid_t all = H5Dget_space(data);
  hsize_t stored = 0;
  ASSERT_GE(H5Dget_num_chunks(data, all, &stored), 0);
  EXPECT_EQ(stored, 2u);  // one tile in frame 0, none in frame 1, one in frame 2
  // The same values through HDF5's own pipeline (which stores every tile): equal bytes.
  hid_t theirs = H5Fcreate((dir / "hdf5.h5").c_str(), H5F_ACC_TRUNC, H5P_DEFAULT, H5P_DEFAULT);
  hsize_t dims[4] = {1, 40, 80, 140};
  hid_t space = H5Screate_simple(4, dims, nullptr);
  hid_t their_data = H5Dcreate2(theirs, "c", H5T_IEEE_F32LE, space, H5P_DEFAULT, dcpl, H5P_DEFAULT);
  std::vector<float> frame2 = frame_at(2);
  ASSERT_GE(H5Dwrite(their_data, H5T_NATIVE_FLOAT, H5S_ALL, H5S_ALL, H5P_DEFAULT, frame2.data()),
            0);
  H5Fflush(theirs, H5F_SCOPE_GLOBAL);
  std::vector<uint8_t> ours = stored_chunk(data, {2, 20, 40, 94}),
                       hdf5 = stored_chunk(their_data, {0, 20, 40, 94});
  EXPECT_GT(ours.size(), 4u);
  EXPECT_EQ(ours, hdf5);
  H5Dclose(their_data);
  H5Sclose(space);
  H5Fclose(theirs);
  H5Sclose(all);
  H5Pclose(dcpl);
  H5Dclose(data);
  H5Fclose(h5);
}

// The writer thread: frames come out in order and whole; a bad frame's error reaches the caller
// (at a later append or at finish) and the file is then never moved into place; the old file stays.
TEST(FieldFile, QueuedWriterKeepsOrderAndReportsAFramesError) {
  test::TempDir dir;
  for (bool background : {true, false}) {
    {
      QueuedFieldWriter writer(dir / "gas.h5", gas_meta(), 3, background);
      for (int t = 0; t < kNt; ++t) {
        std::vector<float> frame = writer.spare_buffer();
        frame = pattern_frame(t);
        writer.append_frame(t, std::move(frame));
      }
      writer.finish();
      EXPECT_EQ(writer.frames(), size_t(kNt));
    }
    FieldFile file(dir / "gas.h5");
    ASSERT_EQ(file.frame_count(), size_t(kNt));
    for (int t = 0; t < kNt; ++t) EXPECT_EQ(file.read_frame(size_t(t)), pattern_frame(t));
  }
  std::string message;
  {
    QueuedFieldWriter writer(dir / "gas.h5", gas_meta());
    writer.append_frame(0, pattern_frame(0));
    std::vector<float> bad = pattern_frame(1);
    bad[gas_meta().grid.index(2, 3, 1)] = std::nanf("");
    writer.append_frame(1, std::move(bad));
    message = error_of([&] {
      for (int t = 2; t < 50; ++t) writer.append_frame(t, pattern_frame(0));
      writer.finish();
    });
  }
  EXPECT_TRUE(has(message, "frame 1")) << message;
  EXPECT_TRUE(has(message, "NaN at cell (x 2, y 3, z 1)")) << message;
  EXPECT_EQ(FieldFile(dir / "gas.h5").frame_count(), size_t(kNt));  // the earlier file stays
}

TEST(FieldSampler, TrilinearIsExactOnLinearFieldsAndTimeModes) {
  test::TempDir dir;
  FieldMetadata m = gas_meta();
  auto linear = [](double x, double y, double z, double t) {
    return 1 + 2 * x + 3 * y - 4 * z + 10 * t;
  };
  {
    FieldWriter writer(dir / "lin.h5", m);
    for (int t = 0; t < 3; ++t) {
      std::vector<float> frame(m.grid.cells());
      for (int z = 0; z < kNz; ++z)
        for (int y = 0; y < kNy; ++y)
          for (int x = 0; x < kNx; ++x)
            frame[m.grid.index(x, y, z)] =
                float(linear((x + 0.5) * 0.1, (y + 0.5) * 0.1, (z + 0.5) * 0.1, t));
      writer.append_frame(t, frame);
    }
    writer.finish();
  }
  FieldSampler sampler(std::make_shared<FieldFile>(dir / "lin.h5"));
  for (double x : {0.05, 0.33, 1.1})
    for (double y : {0.05, 0.47, 0.85})
      for (double z : {0.05, 0.2, 0.35}) {
        EXPECT_NEAR(sampler.value(x, y, z, 1.0, TimeMode::kHold), linear(x, y, z, 1), 1e-4);
        EXPECT_NEAR(sampler.value(x, y, z, 1.75, TimeMode::kHold), linear(x, y, z, 1), 1e-4);
        EXPECT_NEAR(sampler.value(x, y, z, 1.75, TimeMode::kLinear), linear(x, y, z, 1.75), 1e-4);
      }
  // Outside the grid: nearest edge value; after the last frame: the last frame.
  EXPECT_NEAR(sampler.value(-1, 0.05, 0.05, 9, TimeMode::kLinear), linear(0.05, 0.05, 0.05, 2),
              1e-4);
}

TEST(FieldSampler, CacheRespectsBudgetAndThreadsAgree) {
  test::TempDir dir;
  write_pattern(dir / "gas.h5");
  auto file = std::make_shared<FieldFile>(dir / "gas.h5");
  size_t frame_bytes = file->meta().frame_values() * 4;
  FieldSampler small(file, 2 * frame_bytes);
  for (int round = 0; round < 3; ++round)
    for (int t = 0; t < kNt; ++t) small.value(0.3, 0.3, 0.1, t, TimeMode::kHold);
  EXPECT_EQ(small.cache_misses(), size_t(3 * kNt));  // cyclic access over 5 frames, room for 2
  FieldSampler big(file, 10 * frame_bytes);
  for (int round = 0; round < 3; ++round)
    for (int t = 0; t < kNt; ++t) big.value(0.3, 0.3, 0.1, t, TimeMode::kHold);
  EXPECT_EQ(big.cache_misses(), size_t(kNt));

  std::vector<double> expected;
  for (int i = 0; i < 400; ++i)
    expected.push_back(big.value(i % 12 * 0.1, i % 9 * 0.1, 0.2, i % 5, TimeMode::kLinear));
  FieldSampler shared(file, frame_bytes);
  std::vector<std::thread> threads;
  std::atomic<int> wrong{0};
  for (int k = 0; k < 4; ++k) {
    threads.emplace_back([&] {
      for (int i = 0; i < 400; ++i) {
        if (shared.value(i % 12 * 0.1, i % 9 * 0.1, 0.2, i % 5, TimeMode::kLinear) !=
            float(expected[i]))
          ++wrong;
      }
    });
  }
  for (auto& t : threads) t.join();
  EXPECT_EQ(wrong.load(), 0);
  FieldSampler memory(file);
  memory.load_all();
  EXPECT_EQ(memory.value(0.45, 0.35, 0.25, 2, TimeMode::kHold),
            big.value(0.45, 0.35, 0.25, 2, TimeMode::kHold));
  EXPECT_EQ(memory.cache_misses(), 0u);
}

// Round trip with the Python ecosystem: h5py + hdf5plugin read our files and we read theirs.
// Debian's hdf5plugin brings no filters of its own: h5py finds zstd through our libh5zstd.so,
// here from the build tree (scripts/setup.sh also installs it into HDF5's default plugin folder).
TEST(FieldFileInterop, H5pyReadsOursAndWeReadH5py) {
  test::TempDir dir;
  write_pattern(dir / "cpp.h5");
  std::string python = "HDF5_PLUGIN_PATH=" + std::string(AUTOGDM_HDF5_PLUGIN_DIR) +
                       " /usr/bin/python3 " + std::string(AUTOGDM_SOURCE_DIR) +
                       "/tests/interop/h5py_roundtrip.py";
  auto check = test::run_command(python + " check " + (dir / "cpp.h5").string());
  ASSERT_EQ(check.exit_code, 0) << check.output;
  auto write = test::run_command(python + " write " + (dir / "py.h5").string());
  ASSERT_EQ(write.exit_code, 0) << write.output;
  FieldFile file(dir / "py.h5");
  EXPECT_EQ(file.meta().occupancy, gas_meta().occupancy);
  for (int t = 0; t < kNt; ++t) EXPECT_EQ(file.read_frame(t), pattern_frame(t)) << t;
  EXPECT_EQ(file.meta().provenance["tool"], "h5py");
}

}  // namespace autogdm
