#pragma once
// A small AutoGDM / Swarmulator environment folder written by the tests themselves (no published
// data copied): the import tests and the fuzzer start from it.
#include <zlib.h>

#include <cstdint>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <string>

namespace autogdm::test::swarmulator {

inline void write_text(const std::filesystem::path& p, const std::string& text) {
  std::ofstream(p, std::ios::binary) << text;
}

template <class T>
void put(std::string& b, T v) {
  b.append(reinterpret_cast<const char*>(&v), sizeof v);
}

// A 2 x 2 m arena (-1 .. 1) of single-line walls with a spur at x = 0 from y = 0 to 1, a 20 x 20
// gas grid, two frames: cell (i, j) of frame f holds 1000 (f + 1) + 20 i + j (1e-3 ppm).
constexpr int kCells = 20;
inline int gas_value(int f, int i, int j) {
  return 1000 * (f + 1) + 20 * i + j;
}

inline std::string gas_bin(int frames) {
  std::string b;
  put<uint32_t>(b, 0);
  put<uint32_t>(b, 0);
  put<int32_t>(b, frames - 1);
  put<uint64_t>(b, 54);
  auto floats = [&](std::initializer_list<float> v) {
    put<uint64_t>(b, v.size());
    for (float x : v) put(b, x);
  };
  floats({0.55f, 1.55f, 0.5f});
  floats({0, 0, 0});
  floats({2, 2, 1});
  floats({0.1f, 0.1f, 0.1f});
  put<uint64_t>(b, 3);
  for (int32_t n : {kCells, kCells, 10}) put(b, n);
  put<uint64_t>(b, uint64_t(frames));
  for (int f = 0; f < frames; ++f) {
    put<uint64_t>(b, kCells);
    for (int i = 0; i < kCells; ++i) {
      put<uint64_t>(b, kCells);
      for (int j = 0; j < kCells; ++j) put<int32_t>(b, gas_value(f, i, j));
    }
  }
  put<uint64_t>(b, uint64_t(frames));
  for (int f = 0; f < frames; ++f) put<int32_t>(b, gas_value(f, kCells - 1, kCells - 1));
  return b;
}

inline std::string deflate(const std::string& text) {
  uLongf size = compressBound(uLong(text.size()));
  std::string out(size, '\0');
  compress(reinterpret_cast<Bytef*>(out.data()), &size, reinterpret_cast<const Bytef*>(text.data()),
           uLong(text.size()));
  out.resize(size);
  return out;
}

inline std::string gaden_frame(int f) {
  std::string t =
      "env_min(m) 0.0000 0.0000 0.0000\nenv_max(m) 2.0000 2.0000 1.0000\n"
      "NumCells_XYZ 20 20 10\nCellSizes_XYZ[m] 0.1000 0.1000 0.1000\n"
      "GasSourceLocation_XYZ[m] 0.5500 1.5500 0.5000\nGasType ethanol\n"
      "Cell_x\t Cell_y\t Cell_z\t Gas_conc[10^-3ppm]\t Wind_u[10^-3m/s]\t Wind_v[10^-3m/s]\t "
      "Wind_w[10^-3m/s]\n";
  t += "3 4 0 " + std::to_string(gas_value(f, 3, 4)) + " 500 -250 0\n";
  t += "3 4 1 99999 0 0 0\n";  // a higher layer: not read
  t += "5 5 0 7 100 200 0\n";
  return t;
}

inline void write_environment(const std::filesystem::path& d, bool bin = true, bool frames = true) {
  std::filesystem::create_directories(d);
  write_text(d / "walls.txt",
             "-1.0 1.0 1.0 1.0\n-1.0 -1.0 1.0 -1.0\n-1.0 -1.0 -1.0 1.0\n1.0 -1.0 1.0 1.0\n"
             "0.0 1.0 0.0 0.0\n");
  if (bin) write_text(d / "gas_data.bin", gas_bin(2));
  if (frames) {
    std::filesystem::create_directories(d / "gas_simulations");
    for (int f = 0; f < 2; ++f)
      write_text(d / "gas_simulations" / ("iteration_" + std::to_string(f)),
                 deflate(gaden_frame(f)));
  }
  write_text(d / "spawn_pnts.txt", "0.5 -0.5\n-0.5 -0.5\n");
  write_text(d / "headings.txt", "0.0\n1.5707963267948966\n");
  write_text(d / "free_pnts.txt", "0.5 -0.5\n-0.5 -0.5\n0.5 0.5\n");
}

}  // namespace autogdm::test::swarmulator
