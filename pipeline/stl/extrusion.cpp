#include "extrusion.hpp"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>

#include <cmath>
#include <list>
#include <map>

namespace autogdm {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
struct FaceInfo {
  int nesting_level = -1;
  bool in_domain() const { return nesting_level % 2 == 1; }
};
using VertexBase = CGAL::Triangulation_vertex_base_2<Kernel>;
using FaceBaseInfo = CGAL::Triangulation_face_base_with_info_2<FaceInfo, Kernel>;
using FaceBase = CGAL::Constrained_triangulation_face_base_2<Kernel, FaceBaseInfo>;
using Tds = CGAL::Triangulation_data_structure_2<VertexBase, FaceBase>;
using Cdt = CGAL::Constrained_Delaunay_triangulation_2<Kernel, Tds, CGAL::Exact_predicates_tag>;

// Flood fill over unconstrained edges; crossing a constraint raises the nesting level.
void mark_domains(Cdt& cdt) {
  for (auto face = cdt.all_faces_begin(); face != cdt.all_faces_end(); ++face) {
    face->info().nesting_level = -1;
  }
  std::list<Cdt::Edge> border;
  auto flood = [&](Cdt::Face_handle start, int level) {
    if (start->info().nesting_level != -1) return;
    std::list<Cdt::Face_handle> queue = {start};
    while (!queue.empty()) {
      Cdt::Face_handle face = queue.front();
      queue.pop_front();
      if (face->info().nesting_level != -1) continue;
      face->info().nesting_level = level;
      for (int i = 0; i < 3; ++i) {
        Cdt::Face_handle neighbour = face->neighbor(i);
        if (neighbour->info().nesting_level != -1) continue;
        if (cdt.is_constrained(Cdt::Edge(face, i))) {
          border.push_back(Cdt::Edge(face, i));
        } else {
          queue.push_back(neighbour);
        }
      }
    }
  };
  flood(cdt.infinite_face(), 0);
  while (!border.empty()) {
    Cdt::Edge edge = border.front();
    border.pop_front();
    Cdt::Face_handle neighbour = edge.first->neighbor(edge.second);
    if (neighbour->info().nesting_level == -1)
      flood(neighbour, edge.first->info().nesting_level + 1);
  }
}

}  // namespace

std::vector<std::array<LatticePoint, 3>> triangulate_region(
    const std::vector<BoundaryLoop>& loops) {
  Cdt cdt;
  for (const BoundaryLoop& loop : loops) {
    std::vector<Cdt::Vertex_handle> handles;
    for (const LatticePoint& p : loop)
      handles.push_back(cdt.insert(Cdt::Point(double(p.x), double(p.y))));
    for (size_t i = 0; i < handles.size(); ++i) {
      cdt.insert_constraint(handles[i], handles[(i + 1) % handles.size()]);
    }
  }
  mark_domains(cdt);
  std::vector<std::array<LatticePoint, 3>> triangles;
  for (auto face = cdt.finite_faces_begin(); face != cdt.finite_faces_end(); ++face) {
    if (!face->info().in_domain()) continue;
    std::array<LatticePoint, 3> t;
    for (int k = 0; k < 3; ++k) {
      const Cdt::Point& p = face->vertex(k)->point();
      t[k] = {std::llround(p.x()), std::llround(p.y())};
    }
    triangles.push_back(t);
  }
  return triangles;
}

double lattice_to_metres(int64_t k, double cell) {
  double per_metre = 1.0 / cell;
  double whole = std::round(per_metre);
  if (std::abs(per_metre - whole) < 1e-9 * per_metre) return double(k) / whole;
  return double(k) * cell;
}

ExtrudedVolume extrude_region(const std::vector<BoundaryLoop>& loops, double cell, double height,
                              bool one_solid_named, const std::string& solid_name) {
  auto at = [cell](const LatticePoint& p, double z) {
    return Vec3{lattice_to_metres(p.x, cell), lattice_to_metres(p.y, cell), z};
  };
  ExtrudedVolume out;
  StlSolid floor{"floor", {}}, ceiling{"ceiling", {}};
  for (const auto& t : triangulate_region(loops)) {
    floor.triangles.push_back({{at(t[0], 0), at(t[2], 0), at(t[1], 0)}});
    ceiling.triangles.push_back({{at(t[0], height), at(t[1], height), at(t[2], height)}});
  }
  std::vector<StlSolid> walls;
  for (const BoundaryLoop& loop : loops) {
    for (size_t i = 0; i < loop.size(); ++i) {
      const LatticePoint& a = loop[i];
      const LatticePoint& b = loop[(i + 1) % loop.size()];
      std::string name = "wall_" + std::to_string(out.walls.size());
      out.walls.push_back({name, a, b});
      // Region on the left of a -> b, so (a0, b0, b1) faces right: out of the region.
      walls.push_back(
          {name,
           {{{at(a, 0), at(b, 0), at(b, height)}}, {{at(a, 0), at(b, height), at(a, height)}}}});
    }
  }
  if (one_solid_named) {
    StlSolid all{solid_name, {}};
    for (StlSolid* part : {&floor, &ceiling}) {
      all.triangles.insert(all.triangles.end(), part->triangles.begin(), part->triangles.end());
    }
    for (const StlSolid& wall : walls)
      all.triangles.insert(all.triangles.end(), wall.triangles.begin(), wall.triangles.end());
    out.model.push_back(std::move(all));
  } else {
    out.model.push_back(std::move(floor));
    out.model.push_back(std::move(ceiling));
    for (StlSolid& wall : walls) out.model.push_back(std::move(wall));
  }
  return out;
}

}  // namespace autogdm
