// Fit-quality metrics (docs/metrics.md), computed on the final garment.
#pragma once
#include "body_outer_surface.h"
#include "inside_test.h"
#include "types.h"

namespace gf {

struct FitMetrics {
  double garment_inside_body = 0;    // fraction of garment vertices > 1 mm inside the body
  double body_outside_garment = 0;   // fraction of covered body vertices > 1 mm outside G
  int body_covered_vertices = 0;
  double body_poking_through = 0;    // the part of body_outside_garment whose closest point of
                                     // G is inside the body (the rest lies beyond a folded edge
                                     // of G, or in a lining, or over a flap)
  double edge_strain_mean = 0;       // |l/l0 - 1| over garment edges
  double edge_strain_p95 = 0;
  int flipped_faces = 0;             // faces whose normal turned by 90 degrees or more
  int flipped_faces_local = 0;       // faces turned over against the cloth around them
  int body_crossing_edges = 0;       // garment edges through an outer body triangle
  int body_crossing_edges_buried = 0;   // ... through buried body triangles only (inside the body)
  int body_buried_vertices = 0;      // body vertices inside another part: not counted as covered
  int self_crossing_edges_new = 0;   // garment edges through a garment triangle, not so as designed
  double gap_median_mm = 0;          // median |signed distance| of garment vertices
  double loading_contact_mm = 0;     // mean |distance| of vertices matched into loading regions
  int loading_vertices = 0;
};

// What the metrics need of the garment as designed, the same for every fit of it: each face's
// nearest faces (flipped_faces_local) and the edges that cross the garment as designed.
struct RestGarment {
  std::vector<int> face_neighbours;                   // k per face
  int k = 0;
  std::vector<std::pair<int, int>> crossing_edges;    // sorted (a < b)
};
RestGarment rest_garment(const TriMesh& rest, int k = 24);

// @param[in] rest      garment as given (edge rest lengths, normals)
// @param[in] fitted    same topology, fitted positions
// @param[in] region_t  per body vertex loading coefficient (may be empty)
// @param[in] designed  rest_garment(rest), kept between fits of one garment (null: computed)
// @param[in] outer     the body's outer surface (body_outer_surface.h; null: all of it outer):
//                      buried skin is not covered, edges through buried triangles alone are
//                      counted apart from body_crossing_edges
FitMetrics measure_fit(const TriMesh& rest, const MatX3& fitted, const TriMesh& body,
                       const InsideTest& body_inside, const VecX& region_t,
                       const RestGarment* designed = nullptr, const BodyOuterSurface* outer = nullptr);

// Faces of F whose normal turned by 90 degrees or more from `before` to `after`.
int flipped_faces(const MatX3i& F, const MatX3& before, const MatX3& after);

// Faces of F turned over against the rigid motion of the cloth around them: the rotation that
// best maps the k nearest face centres in `before` onto `after` (Kabsch), applied to the face's
// normal before, disagrees in sign with its normal after. A limb turned 90 degrees by a pose
// flips nothing by itself; a fold, a spike or an inverted patch does.
int flipped_faces_local(const MatX3i& F, const MatX3& before, const MatX3& after, int k = 24);
// The same with the neighbourhoods of rest_garment(before).
int flipped_faces_local(const MatX3i& F, const MatX3& before, const MatX3& after, const RestGarment& designed);

// Edges of (V, F), each counted once, that cross a triangle of `other` (exact segment tests),
// of those `skip` (a flag per triangle of `other`, may be null) does not flag; skipped_only
// (may be null) gets the number of edges that cross flagged triangles alone.
int crossing_edges(const MatX3& V, const MatX3i& F, const TriangleBvh& other, const char* skip = nullptr,
                   int* skipped_only = nullptr);

// Edges of F that cross a triangle of their own mesh (sharing no vertex with them) in `after`
// and did not in `before`.
int new_self_crossing_edges(const MatX3i& F, const MatX3& before, const TriangleBvh& after);
// The same with the crossings of rest_garment(before).
int new_self_crossing_edges(const TriangleBvh& after, const RestGarment& designed);

}  // namespace gf
