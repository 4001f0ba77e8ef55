#include "self_crossing.h"

#include <algorithm>
#include <cmath>
#include <tuple>

namespace gf {

void sort_crossings(std::vector<EdgeCrossing>& crossings) {
  auto key = [](const EdgeCrossing& e) { return std::make_tuple(e.a, e.b, e.triangle); };
  std::sort(crossings.begin(), crossings.end(),
            [&](const EdgeCrossing& x, const EdgeCrossing& y) { return key(x) < key(y); });
  crossings.erase(std::unique(crossings.begin(), crossings.end(),
                              [&](const EdgeCrossing& x, const EdgeCrossing& y) { return key(x) == key(y); }),
                  crossings.end());
}

std::vector<EdgeCrossing> self_crossings(const TriangleBvh& bvh, const char* moved) {
  const MatX3& V = bvh.positions();
  const MatX3i& F = bvh.triangles();
  std::vector<std::pair<int, int>> pairs;
  bvh.overlapping_pairs(pairs, moved);
  std::vector<EdgeCrossing> out;
  auto edges_through = [&](int from, int through) {
    const Vec3 a = V.row(F(through, 0)), b = V.row(F(through, 1)), c = V.row(F(through, 2));
    for (int k = 0; k < 3; ++k) {
      int i = F(from, k), j = F(from, (k + 1) % 3);
      if (i > j) std::swap(i, j);
      double t;
      if (segment_crosses_triangle(V.row(i), V.row(j), a, b, c, t)) out.push_back({i, j, through, t});
    }
  };
  for (const auto& [f, g] : pairs) {
    edges_through(f, g);
    edges_through(g, f);
  }
  sort_crossings(out);   // an edge of two triangles is found from both
  return out;
}

}  // namespace gf
