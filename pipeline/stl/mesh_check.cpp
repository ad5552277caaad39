#include "mesh_check.hpp"

#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Polygon_mesh_processing/connected_components.h>
#include <CGAL/Polygon_mesh_processing/measure.h>
#include <CGAL/Polygon_mesh_processing/orientation.h>
#include <CGAL/Polygon_mesh_processing/polygon_soup_to_polygon_mesh.h>
#include <CGAL/Polygon_mesh_processing/self_intersections.h>
#include <CGAL/Polygon_mesh_processing/shape_predicates.h>
#include <CGAL/Surface_mesh.h>
#include <CGAL/boost/graph/helpers.h>

#include <cmath>
#include <map>
#include <tuple>

#include "autogdm/formats/error.hpp"
#include "autogdm/formats/number_format.hpp"

namespace autogdm {
namespace {

using Kernel = CGAL::Exact_predicates_inexact_constructions_kernel;
using Point = Kernel::Point_3;
using Mesh = CGAL::Surface_mesh<Point>;
namespace PMP = CGAL::Polygon_mesh_processing;

std::string describe(const Vec3& p) {
  std::string out(1, '(');
  out += format_point(p, ", ");
  out += ')';
  return out;
}

}  // namespace

MeshReport check_closed_mesh(const StlModel& model, const std::string& what,
                             double expected_volume) {
  std::map<std::tuple<double, double, double>, size_t> index_of;
  std::vector<Point> points;
  std::vector<Vec3> positions;
  std::vector<std::vector<size_t>> polygons;
  std::vector<std::string> owner;
  for (const StlSolid& solid : model) {
    for (const Triangle& t : solid.triangles) {
      Vec3 n = triangle_normal(t);
      if (n.x == 0 && n.y == 0 && n.z == 0) {
        throw Error(what + ": degenerate (zero-area) triangle in solid '" + solid.name + "' at " +
                    describe(t.v[0]));
      }
      std::vector<size_t> polygon;
      for (const Vec3& p : t.v) {
        auto [it, inserted] = index_of.emplace(std::tuple{p.x, p.y, p.z}, points.size());
        if (inserted) {
          points.emplace_back(p.x, p.y, p.z);
          positions.push_back(p);
        }
        polygon.push_back(it->second);
      }
      polygons.push_back(polygon);
      owner.push_back(solid.name);
    }
  }
  MeshReport report;
  report.triangles = polygons.size();
  report.vertices = points.size();

  // Every edge in exactly two triangles, once in each direction: closed, manifold, consistent.
  std::map<std::pair<size_t, size_t>, int> directed;
  for (const auto& polygon : polygons) {
    for (size_t k = 0; k < 3; ++k) ++directed[{polygon[k], polygon[(k + 1) % 3]}];
  }
  for (const auto& [edge, count] : directed) {
    std::string where = describe(positions[edge.first]) + " - " + describe(positions[edge.second]);
    auto reverse = directed.find({edge.second, edge.first});
    if (count > 1) {
      throw Error(what + ": edge " + where + " is used " + std::to_string(count) +
                  " times in the same direction (inconsistent orientation or non-manifold edge)");
    }
    if (reverse == directed.end()) {
      throw Error(what + ": edge " + where +
                  " belongs to only one triangle (the surface has a hole)");
    }
  }
  report.edges = directed.size() / 2;
  if (!PMP::is_polygon_soup_a_polygon_mesh(polygons)) {
    throw Error(what +
                ": the surface is not a manifold polygon mesh (a vertex joins separate sheets)");
  }

  Mesh mesh;
  PMP::polygon_soup_to_polygon_mesh(points, polygons, mesh);
  if (!CGAL::is_closed(mesh)) throw Error(what + ": the surface is not closed");
  for (auto face : mesh.faces()) {
    if (PMP::is_degenerate_triangle_face(face, mesh)) {
      throw Error(what + ": degenerate triangle (collinear vertices) in solid '" +
                  owner[face.idx()] + "'");
    }
  }
  std::vector<std::pair<Mesh::Face_index, Mesh::Face_index>> crossing;
  PMP::self_intersections(mesh, std::back_inserter(crossing));
  if (!crossing.empty()) {
    throw Error(what + ": " + std::to_string(crossing.size()) +
                " pairs of triangles intersect, e.g. in solids '" + owner[crossing[0].first.idx()] +
                "' and '" + owner[crossing[0].second.idx()] + "'");
  }
  if (!PMP::is_outward_oriented(mesh) || !PMP::does_bound_a_volume(mesh)) {
    throw Error(what + ": triangles are not oriented outward around a volume");
  }
  auto component_map = mesh.add_property_map<Mesh::Face_index, size_t>("f:component", 0).first;
  report.components = PMP::connected_components(mesh, component_map);
  report.volume = PMP::volume(mesh);
  report.area = PMP::area(mesh);
  if (expected_volume >= 0 &&
      std::abs(report.volume - expected_volume) > 1e-6 * std::max(expected_volume, 1e-12)) {
    throw Error(what + ": encloses " + format_number(report.volume) +
                " m^3 but the free area times " + "the height is " +
                format_number(expected_volume) + " m^3");
  }
  return report;
}

}  // namespace autogdm
