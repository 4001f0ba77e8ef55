// Where a garment passes through itself: an edge of it crossing one of its triangles that
// shares no vertex with the edge (DESIGN.md: the paper leaves garment self-penetration alone).
#pragma once
#include <vector>

#include "bvh.h"

namespace gf {

struct EdgeCrossing {
  int a, b;       // the edge, a < b
  int triangle;
  double t;       // where along a -> b it crosses (0..1)
};

// Every crossing of an edge of the BVH's mesh through one of its triangles, once each, sorted by
// (a, b, triangle). Candidates from TriangleBvh::overlapping_pairs, then an exact test. With
// `moved` (a flag per triangle), only those between triangles of which one is flagged.
std::vector<EdgeCrossing> self_crossings(const TriangleBvh& bvh, const char* moved = nullptr);

// Orders crossings as self_crossings() returns them, and drops repeats.
void sort_crossings(std::vector<EdgeCrossing>& crossings);

// Whether the segment p -> q crosses triangle (a, b, c) strictly inside it; t along p -> q.
bool segment_crosses_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b,
                              const Vec3& c, double& t);

}  // namespace gf
