// Matching pairs between garment and body (paper §5.2, Eqs. 6-8).
#pragma once
#include "bvh.h"
#include "types.h"

namespace gf {

// Normals of G taken from a copy smoothed by mean-curvature flow (Desbrun et al. 1999), so
// that wrinkles and ruffles do not disturb matching.
MatX3 smoothed_normals(const TriMesh& garment, int iterations = 5, double step = 0.5);

struct MatchingPairs {
  MatX3 point;      // p_i on the body, per garment vertex
  VecXi triangle;   // body triangle of p_i (-1: no candidate within the search radius)
  MatX3 bary;       // barycentrics of p_i in that triangle
  VecX c;           // correctness coefficient (Eq. 7)
  VecX t;           // loading coefficient at p_i (interpolated from per-vertex t)
  VecX weight;      // lambda_i (Eq. 8); 0 outside loading regions
};

// @param[in] garment         G (current positions)
// @param[in] garment_normals from smoothed_normals()
// @param[in] body            H; body_normals its vertex normals
// @param[in] body_bvh        BVH over H
// @param[in] region_t        per body vertex loading coefficient
// @param[in] search_radius_m candidates within this distance (the paper's 5 cm leaves)
MatchingPairs match_garment_to_body(const TriMesh& garment, const MatX3& garment_normals,
                                    const TriMesh& body, const MatX3& body_normals,
                                    const TriangleBvh& body_bvh, const VecX& region_t,
                                    double search_radius_m = 0.05);

}  // namespace gf
