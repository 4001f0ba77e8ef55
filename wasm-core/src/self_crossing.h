// Where a garment passes through itself: an edge of it crossing one of its triangles that
// shares no vertex with the edge (the paper leaves garment self-penetration alone; see
// docs/architecture.md), and how the adjustment undoes the crossings a fit makes.
#pragma once
#include <vector>

#include "inside_test.h"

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

// The crossings of the BVH's mesh at its positions X: found again only for triangles that moved
// since they were last found at `found_at` (all of them when found_at is empty). Updates both.
void update_self_crossings(const TriangleBvh& bvh, std::vector<EdgeCrossing>& found, MatX3& found_at);

// A point of G on the wrong side of another layer of G (an edge crossing a triangle), and
// where it goes. key: the vertex, or nv + triangle * nv + vertex for a point of a triangle.
struct CrossingHit {
  long long key;
  Eigen::Vector3i vertex;
  Vec3 weight;
  Vec3 target;
};

// What undoes crossings of G (positions X, rest positions rest_V, faces F) through itself:
// the layer that was outside at rest moves out over the other, by the offset, where the edge
// lay wholly on one side of the triangle at rest and near it (nested layers: a turned-in cuff
// in its sleeve, a lining in its shell). Not where G crossed itself as given
// (`designed`, per vertex), nor inside the body (the body's fixes rule there). side: G's
// outward side per face; face_normal: outward unit normals at X. One hit per moved point (the
// largest move asked of it); *count: the crossings that asked for one.
std::vector<CrossingHit> apart_moves(const std::vector<EdgeCrossing>& crossings, const MatX3& X,
                                     const MatX3& rest_V, const MatX3i& F,
                                     const std::vector<double>& side, const MatX3& face_normal,
                                     const std::vector<char>& designed, const InsideTest& body,
                                     double offset_m, int* count);

}  // namespace gf
