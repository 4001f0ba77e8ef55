// Matching pairs between garment and body (paper §5.2, Eqs. 6-8).
#pragma once
#include <Eigen/SparseCholesky>
#include <memory>
#include "bvh.h"
#include "laplacian.h"
#include "types.h"

namespace gf {

// Normals of G taken from a copy smoothed by curvature flow (Desbrun et al. 1999, implicit
// steps (M - dt C) V' = M V with the cotangent matrix C and vertex areas M of G), so that
// wrinkles and ruffles do not disturb matching (§5.2). C and M are those of the shape the flow
// is built on (Desbrun's linearised flow), so one factorization serves every step, and every
// later pose of the same garment (alignment barely stretches it).
class CurvatureFlow {
 public:
  CurvatureFlow() = default;
  // @param[in] shape  G's topology and the shape whose C and M the flow keeps
  // @param[in] step   dt of each step in units of the shape's squared mean edge length: a step
  //                   smooths over about sqrt(step) edge rings, whatever the resolution
  CurvatureFlow(const TriMesh& shape, double step);
  // Vertex normals of positions V (same topology) after `iterations` steps (0..1000; 0 gives
  // V's own). \note Normals follow the face orientation (unit length; zero for isolated
  // vertices).
  MatX3 smoothed_normals(const MatX3& V, int iterations) const;

 private:
  MatX3i F_;
  VecX area_;
  std::unique_ptr<Eigen::SimplicialLDLT<SparseMat>> solver_;   // null: no smoothing
};

struct MatchingPairs {
  MatX3 point;      // p_i on the body, per garment vertex
  VecXi triangle;   // body triangle of p_i (-1: no candidate within the search radius)
  MatX3 bary;       // barycentrics of p_i in that triangle
  VecX c;           // correctness coefficient (Eq. 7)
  VecX t;           // loading coefficient at p_i (interpolated from per-vertex t)
  VecX weight;      // lambda_i (Eq. 8); 0 outside loading regions
};

// Eq. 6: for each garment vertex v, among the closest points of the body triangles near it,
// the one minimising |p - v| exp(|1 - n_H(p) . n_G(v)|), n_H interpolated from body_normals.
// No triangle farther than the plain closest point's score can win, so the search is exact.
// Eq. 7: c_i = |r_i - (r_i . u_i) u_i|, r_i = p_i - v_i, u_i the direction of the mean of the
// neighbours' r_j. Eq. 8: weight = t(p_i) exp(1 - c_i / mean c) (mean over matched vertices),
// 0 where t(p_i) = 0 or nothing lies within the search radius (then triangle = -1 and point
// is the plain closest point).
// @param[in] garment         G (current positions)
// @param[in] garment_normals from CurvatureFlow::smoothed_normals(), turned to face away from the body
// @param[in] body            H; body_normals its vertex normals
// @param[in] body_bvh        BVH over H
// @param[in] region_t        per body vertex loading coefficient (may be empty: all 0)
// @param[in] search_radius_m candidates within this distance (the paper's 5 cm leaves)
// Sets t and weight of pairs (Eq. 8) for other loading coefficients: the pairs themselves
// (Eqs. 6-7) do not depend on them, so an edit of the regions reuses them.
void set_loading_weights(MatchingPairs& pairs, const TriMesh& body, const VecX& region_t);

MatchingPairs match_garment_to_body(const TriMesh& garment, const MatX3& garment_normals,
                                    const TriMesh& body, const MatX3& body_normals,
                                    const TriangleBvh& body_bvh, const VecX& region_t,
                                    double search_radius_m = 0.05);

}  // namespace gf
