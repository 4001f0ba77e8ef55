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
// (a, b, triangle). Candidates from TriangleBvh::overlapping_pairs, then segment_crosses_triangle. With
// `moved` (a flag per triangle), only those between triangles of which one is flagged.
std::vector<EdgeCrossing> self_crossings(const TriangleBvh& bvh, const char* moved = nullptr);

// Orders crossings as self_crossings() returns them, and drops repeats.
void sort_crossings(std::vector<EdgeCrossing>& crossings);

}  // namespace gf
