// Bounding volume hierarchy over the triangles of a mesh: closest points, ray casts and
// radius queries (matching pairs §5.2, penetration §5.3, embedding §4.1, metrics, picking).
// Inside/outside and signed distance over it: inside_test.h.
#pragma once
#include <limits>
#include <utility>
#include <vector>

#include "types.h"

namespace gf {

struct ClosestPoint {
  int triangle = -1;   // -1 when nothing was found within the search radius
  Vec3 point;          // closest point on the mesh
  Vec3 bary;           // barycentric coordinates of point in triangle (sum 1, each in [0,1])
  double distance = std::numeric_limits<double>::infinity();
};

struct RayHit {
  int triangle = -1;
  double t = 0;        // distance along the (unit) direction
  Vec3 bary;
};

// Whether the segment p -> q crosses triangle (a, b, c) strictly inside both; t along p -> q.
bool segment_crosses_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b,
                              const Vec3& c, double& t);

// Exact closest point on triangle (a, b, c) to p; returns the squared distance.
// \note Degenerate (zero-area) triangles fall back to their edges, so no NaN can come out.
//       Barycentrics of an edge or vertex region are exactly 0 where the point is off them.
double closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                                 Vec3& point, Vec3& bary);

class TriangleBvh {
 public:
  TriangleBvh() = default;
  // Builds over mesh.F (binned SAH, leaves of at most 4 triangles); keeps a copy of the
  // positions (rebuild or refit() after moving them). Throws invalid_argument for indices out
  // of range or non-finite positions.
  explicit TriangleBvh(const TriMesh& mesh);
  // Recomputes the node boxes for new positions of the same vertices (same topology).
  void refit(const MatX3& V);

  bool empty() const;
  // Closest point on the mesh to p, searching only within max_distance; with skip (one flag
  // per triangle of the mesh), among the triangles not flagged.
  ClosestPoint closest(const Vec3& p,
                       double max_distance = std::numeric_limits<double>::infinity(),
                       const char* skip = nullptr) const;
  // First hit of the ray origin + t * dir, 0 <= t <= t_max (dir need not be unit; t and t_max
  // are distances along the unit direction). Returns triangle -1 when nothing is hit.
  RayHit raycast(const Vec3& origin, const Vec3& dir,
                 double t_max = std::numeric_limits<double>::infinity()) const;
  // Every intersection of the infinite line origin + t * dir (t of any sign), sorted by t.
  // \note A crossing through a shared edge or vertex is reported once (hits closer than
  //       1e-9 * mesh size along the line are merged); hits is cleared first.
  void line_hits(const Vec3& origin, const Vec3& dir, std::vector<RayHit>& hits) const;
  // Triangles whose bounding box is within radius of p (a candidate set, not exact).
  // out is cleared first.
  void triangles_near(const Vec3& p, double radius, std::vector<int>& out) const;

  // Every pair of triangles (i < j) whose bounding boxes overlap and that share no vertex: the
  // candidates for the mesh passing through itself. With `moved` (a flag per triangle), only
  // the pairs with a flagged triangle. out is cleared first.
  void overlapping_pairs(std::vector<std::pair<int, int>>& out, const char* moved = nullptr) const;

  const MatX3& positions() const { return V_; }
  const MatX3i& triangles() const { return F_; }

 private:
  friend class InsideTest;   // walks the hierarchy for the winding number (inside_test.h)
  // Depth of a walk's explicit stack: > the build's deepest SAH path (40) + log2(INT_MAX) + 2.
  static constexpr int kStackSize = 256;
  // 32 bytes, so that the two children (always adjacent) share one cache line. Boxes are in
  // float, rounded outwards, so they stay conservative.
  struct Node {
    float lo[3];
    int index;    // leaf: first triangle in order_; inner node: left child (right = index + 1)
    float hi[3];
    int count;    // leaf: triangle count (> 0); inner node: 0
    bool leaf() const { return count > 0; }
  };
  void update_boxes();
  // Bounds of each triangle in order_ (3 floats each, rounded outwards).
  void triangle_bounds(std::vector<float>& lo, std::vector<float>& hi) const;
  // Descends the hierarchy against itself: visit(i, j) (positions in order_, i < j within a
  // leaf) for the triangles of every two leaves whose boxes overlap, and within every leaf.
  // With `live` (a flag per node), only node pairs of which one is live.
  template <class Visit>
  void visit_overlapping_leaves(const char* live, Visit visit) const;
  MatX3 V_;
  MatX3i F_;
  std::vector<Node> nodes_;      // nodes_[0] is the root; children come after their parent
  std::vector<int> order_;
  std::vector<double> corners_;  // 9 coordinates per triangle, in order_ (cache-friendly leaves)
  double scale_ = 1;             // bounding box diagonal, for relative tolerances
};

// Defined here for the walks in bvh.cpp and inside_test.cpp, which both instantiate it.
template <class Visit>
void TriangleBvh::visit_overlapping_leaves(const char* live, Visit visit) const {
  auto overlap = [](const Node& x, const Node& y) {
    for (int k = 0; k < 3; ++k)
      if (x.lo[k] > y.hi[k] || y.lo[k] > x.hi[k]) return false;
    return true;
  };
  // Node pairs to visit; (a, a) stands for the pairs within a.
  std::vector<std::pair<int, int>> stack{{0, 0}};
  while (!stack.empty()) {
    const auto [u, v] = stack.back();
    stack.pop_back();
    if (live && !live[u] && !live[v]) continue;
    const Node& x = nodes_[u];
    const Node& y = nodes_[v];
    if (u == v) {
      if (x.leaf()) {
        for (int i = x.index; i < x.index + x.count; ++i)
          for (int j = i + 1; j < x.index + x.count; ++j) visit(i, j);
      } else {
        stack.push_back({x.index, x.index});
        stack.push_back({x.index + 1, x.index + 1});
        stack.push_back({x.index, x.index + 1});
      }
      continue;
    }
    if (!overlap(x, y)) continue;
    if (x.leaf() && y.leaf()) {
      for (int i = x.index; i < x.index + x.count; ++i)
        for (int j = y.index; j < y.index + y.count; ++j) visit(i, j);
    } else if (!x.leaf() && (y.leaf() || u < v)) {   // descend one side (a parent first)
      stack.push_back({x.index, v});
      stack.push_back({x.index + 1, v});
    } else {
      stack.push_back({u, y.index});
      stack.push_back({u, y.index + 1});
    }
  }
}

}  // namespace gf
