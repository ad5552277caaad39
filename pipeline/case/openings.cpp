#include "openings.hpp"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>

namespace autogdm {
namespace {

struct Surface {
  double x0, y0, x1, y1, nx, ny, length;
};

Surface surface(const Json& wall) {
  Surface s{wall["from"][0],
            wall["from"][1],
            wall["to"][0],
            wall["to"][1],
            wall["outward_normal"][0],
            wall["outward_normal"][1],
            0};
  s.length = std::hypot(s.x1 - s.x0, s.y1 - s.y0);
  return s;
}

// Edmonds-Karp on a residual graph in adjacency-array form.
class FlowGraph {
 public:
  explicit FlowGraph(int nodes) : first_(size_t(nodes), -1) {}
  void add(int from, int to, int capacity) {
    edges_.push_back({to, capacity, first_[size_t(from)]});
    first_[size_t(from)] = int(edges_.size()) - 1;
    edges_.push_back({from, 0, first_[size_t(to)]});
    first_[size_t(to)] = int(edges_.size()) - 1;
  }
  int max_flow(int source, int sink, int limit) {
    int flow = 0;
    std::vector<int> via(first_.size());
    while (flow < limit) {
      std::fill(via.begin(), via.end(), -1);
      std::deque<int> queue{source};
      via[size_t(source)] = -2;
      while (!queue.empty() && via[size_t(sink)] == -1) {
        int u = queue.front();
        queue.pop_front();
        for (int e = first_[size_t(u)]; e >= 0; e = edges_[size_t(e)].next) {
          const Edge& edge = edges_[size_t(e)];
          if (edge.capacity > 0 && via[size_t(edge.to)] == -1) {
            via[size_t(edge.to)] = e;
            queue.push_back(edge.to);
          }
        }
      }
      if (via[size_t(sink)] == -1) break;
      // Unit vertex capacities: every augmenting path carries one unit.
      for (int v = sink; v != source;) {
        int e = via[size_t(v)];
        edges_[size_t(e)].capacity -= 1;
        edges_[size_t(e ^ 1)].capacity += 1;
        v = edges_[size_t(e ^ 1)].to;
      }
      ++flow;
    }
    return flow;
  }

 private:
  struct Edge {
    int to, capacity, next;
  };
  std::vector<int> first_;
  std::vector<Edge> edges_;
};

}  // namespace

std::vector<int> cells_along(const OccupancyGrid& plan, double cell, const Json& wall) {
  Surface s = surface(wall);
  int samples = std::max(1, int(std::ceil(s.length / (0.25 * cell))));
  std::vector<int> out;
  for (int k = 0; k < samples; ++k) {
    double t = (k + 0.5) / samples;
    double x = s.x0 + t * (s.x1 - s.x0) - 0.5 * cell * s.nx;
    double y = s.y0 + t * (s.y1 - s.y0) - 0.5 * cell * s.ny;
    int i = int(std::floor(x / cell)), j = int(std::floor(y / cell));
    if (!plan.is_free(i, j)) continue;
    int id = j * plan.width + i;
    if (std::find(out.begin(), out.end(), id) == out.end()) out.push_back(id);
  }
  return out;
}

int narrowest_passage_cells(const OccupancyGrid& plan, const std::vector<int>& a,
                            const std::vector<int>& b) {
  if (a.empty() || b.empty()) return 0;
  int n = plan.width * plan.height;
  // Cell c: node 2c (in) -> 2c+1 (out) with capacity 1; out -> neighbour's in unbounded.
  int source = 2 * n, sink = 2 * n + 1, big = std::numeric_limits<int>::max() / 4;
  FlowGraph graph(2 * n + 2);
  for (int y = 0; y < plan.height; ++y) {
    for (int x = 0; x < plan.width; ++x) {
      if (!plan.is_free(x, y)) continue;
      int c = y * plan.width + x;
      graph.add(2 * c, 2 * c + 1, 1);
      const int d[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
      for (const auto& o : d) {
        if (plan.is_free(x + o[0], y + o[1]))
          graph.add(2 * c + 1, 2 * ((y + o[1]) * plan.width + x + o[0]), big);
      }
    }
  }
  for (int c : a) graph.add(source, 2 * c, big);
  for (int c : b) graph.add(2 * c + 1, sink, big);
  return graph.max_flow(source, sink, int(std::min(a.size(), b.size())));
}

bool on_envelope(const OccupancyGrid& plan, double cell, const Json& wall) {
  Surface s = surface(wall);
  int samples = std::max(1, int(std::ceil(s.length / cell)));
  int open = 0;
  for (int k = 0; k < samples; ++k) {
    double t = (k + 0.5) / samples;
    double x = s.x0 + t * (s.x1 - s.x0), y = s.y0 + t * (s.y1 - s.y0);
    bool room_behind = false;
    for (double step = 0.5 * cell;; step += 0.5 * cell) {
      int i = int(std::floor((x + step * s.nx) / cell)),
          j = int(std::floor((y + step * s.ny) / cell));
      if (!plan.inside(i, j)) break;
      if (plan.is_free(i, j)) {
        room_behind = true;
        break;
      }
    }
    open += !room_behind;
  }
  return 2 * open >= samples;
}

}  // namespace autogdm
