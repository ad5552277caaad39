#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <string_view>
#include <vector>

namespace autogdm {

struct Vec3 {
  double x = 0, y = 0, z = 0;
  bool operator==(const Vec3&) const = default;
};

struct Triangle {
  std::array<Vec3, 3> v;  // counter-clockwise seen from outside: normal by the right-hand rule
};

// A named surface of a triangulated model; ASCII STL keeps the name as "solid NAME".
struct StlSolid {
  std::string name;
  std::vector<Triangle> triangles;
};

using StlModel = std::vector<StlSolid>;

Vec3 triangle_normal(const Triangle& t);  // unit normal, zero for a degenerate triangle
// "x y z" (or with another separator) in the C locale.
std::string format_point(const Vec3& p, std::string_view separator = " ");

// ASCII STL, one "solid NAME ... endsolid NAME" block per solid, numbers in the C locale.
std::string encode_ascii_stl(const StlModel& model);
void write_ascii_stl(const std::filesystem::path& path, const StlModel& model);
// Binary STL through assimp's exporter. Binary STL has no solid names: all solids become one.
void write_binary_stl(const std::filesystem::path& path, const StlModel& model);
// Reads ASCII (several named solids) or binary STL; throws naming the file and line on bad input.
StlModel read_stl(const std::filesystem::path& path);

}  // namespace autogdm
