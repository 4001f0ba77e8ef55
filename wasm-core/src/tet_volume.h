// Tetrahedral volume of a garment (paper §4.2 steps 1-5): caps over boundary loops, voxels,
// flood fill of the outside, 6 tets per valid voxel, barycentric encoding of garment vertices.
#pragma once
#include "types.h"

namespace gf {

struct TetVolume {
  MatX3 V;                 // tet vertices (voxel corners), #N by 3
  MatX4i T;                // tets, #T by 4, positively oriented: (v1-v0).((v2-v0)x(v3-v0)) > 0
  VecXi garment_tet;       // for each garment vertex, the tet that holds it
  MatX4 garment_bary;      // its barycentric coordinates there (each in [0,1], sum 1)
  double voxel_size_m = 0;
  int valid_voxels = 0;
  Vec3 origin = Vec3::Zero();      // corner of voxel (0,0,0)
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();
  std::vector<int> voxel_first_tet;  // per grid voxel: index of its first tet (6 in a row), -1

  // Counts for the report.
  int surface_voxels = 0;          // valid voxels touching G or a cap (the rest: inside)
  int boundary_loop_count = 0;     // boundary loops of G that were capped
  int cap_triangles = 0;

  // Finds the tet holding p; false when p is outside the volume. bary sums to 1, each in [0,1].
  bool locate(const Vec3& p, int& tet, Vec4& bary) const;
  // Grid voxel (x fastest) of voxel coordinates (i, j, k); no range check.
  int voxel_index(int i, int j, int k) const { return i + dims[0] * (j + dims[1] * k); }
};

// Builds the volume. Throws Error(degenerate_input) for an empty garment or a voxel size that
// would give more than max_voxels voxels in the bounding box, Error(invalid_argument) for
// non-finite positions, out-of-range indices or a voxel size that is not positive.
// \note Caps are fans from each loop's centroid, which for the near-planar loops of garments
//       (cuffs, hems, necklines) covers the same voxels as the loop's convex hull.
TetVolume build_tet_volume(const TriMesh& garment, double voxel_size_m,
                           int max_voxels = 4000000);

// Default voxel size for a garment: small enough to keep arm and torso apart on usual garments,
// large enough to keep the volume near a node budget (the volumetric solve grows fast with it).
double default_voxel_size(const TriMesh& garment);

// The tets of T that positions X turn inside out (volume <= 0; T is positively oriented).
std::vector<int> inverted_tets(const MatX4i& T, const MatX3& X);

// G from deformed tet vertices (Eq. 2): v_i = sum_k bary_ik * tetV(T(tet_i, k)).
MatX3 decode_garment(const TetVolume& vol, const MatX3& tet_vertices);

// Boundary loops of a triangle mesh (vertex indices in order), used for the caps.
// Loops follow the faces' orientation; open chains (at non-manifold vertices) are returned too.
std::vector<std::vector<int>> boundary_loops(const MatX3i& F);

}  // namespace gf
