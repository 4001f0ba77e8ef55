// Inside/outside and signed distance to a closed (or nearly closed) surface, over its BVH:
// what keeps the garment out of the body (§5.3), the metrics' penetration counts, the drape's
// collisions.
#pragma once
#include <limits>
#include <vector>

#include "bvh.h"

namespace gf {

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
