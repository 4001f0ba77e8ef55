// Bounding volume hierarchy over the triangles of a mesh: closest points, ray casts and
// radius queries (matching pairs §5.2, penetration §5.3, embedding §4.1, metrics, picking).
#pragma once
#include <limits>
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
  friend class InsideTest;   // walks the hierarchy for the winding number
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

// Robust inside/outside queries against a closed (or nearly closed) surface.
class InsideTest {
 public:
  InsideTest() = default;
  explicit InsideTest(const TriMesh& mesh);
  const TriangleBvh& bvh() const { return bvh_; }
  // Signed distance: negative inside. Sign by angle-weighted pseudo-normals at the closest
  // feature (exact for watertight meshes), or by the winding number where the mesh is open.
  // \note When nothing lies within max_distance, returns +-max_distance (sign from the winding
  //       number) and leaves closest->triangle = -1.
  double signed_distance(const Vec3& p, ClosestPoint* closest = nullptr,
                         double max_distance = std::numeric_limits<double>::infinity()) const;
  // Generalized winding number (about 1 inside, 0 outside), for meshes with holes.
  // Hierarchical: far nodes by their area-weighted normal dipole (Barill et al. 2018).
  double winding_number(const Vec3& p) const;
  // Exact generalized winding number (Jacobson et al. 2013): sum over every triangle. O(#F).
  double winding_number_exact(const Vec3& p) const;
  bool inside(const Vec3& p) const { return signed_distance(p) < 0; }
  // Every edge has exactly two faces, used once in each direction (pseudo-normal signs exact).
  bool watertight() const { return watertight_; }
  // Triangles of a watertight mesh that lie inside another part of it (self-intersections:
  // toes, armpits, seated thighs) or cross one; near them the sign comes from the winding number.
  int buried_triangles() const { return buried_count_; }
  bool buried(int triangle) const { return buried_[size_t(triangle)] != 0; }
  // Closest point on the triangles no other part buries: the way out for a point inside the
  // body under a buried sheet (a seated thigh inside the belly), whose plain closest point is
  // on that sheet. The plain closest point where nothing is buried.
  ClosestPoint closest_exposed(const Vec3& p,
                               double max_distance = std::numeric_limits<double>::infinity()) const;
  // Where p, inside with `closest` its closest point, gets out: `closest`, or the closest
  // exposed point when `closest` lies on a buried sheet.
  ClosestPoint way_out(const Vec3& p, const ClosestPoint& closest) const;

 private:
  TriangleBvh bvh_;
  MatX3 face_normal_;
  MatX3 vertex_pseudo_normal_;
  MatX3 edge_pseudo_normal_;     // row 3 f + k: edge F(f,k) -> F(f,(k+1)%3), sum of face normals
  bool watertight_ = false;
  std::vector<char> buried_;     // per triangle (see buried_triangles())
  int buried_count_ = 0;
  void find_buried(const std::vector<int>& neighbour);
  // Per BVH node, for the far-field expansion of the winding number (Barill et al. 2018):
  // area-weighted normal N = sum a_t n_t, area-weighted centre c, radius r around c, and the
  // second-order moment C = sum a_t (centroid_t - c) n_t^T.
  struct WindingNode {
    Vec3 normal, centre;
    double radius = 0;
    Eigen::Matrix3d moment;
  };
  std::vector<WindingNode> winding_nodes_;
};

}  // namespace gf
