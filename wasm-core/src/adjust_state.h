// The state LocalAdjuster::adjust() iterates on (local_adjust.h), pass after pass, and which the
// next call from the same start on the same body starts from: the warm start is this state as
// the last call left it. Internal to the adjuster: local_adjust.cpp (start, solve, passes) and
// penetration.cpp (the tests of G against the body).
#pragma once
#include <chrono>
#include <unordered_map>
#include <vector>

#include "edge_contact.h"
#include "local_adjust.h"
#include "self_crossing.h"

namespace gf {

// A garment vertex inside the body, and where §5.3 puts it: its closest body point, pushed
// out along the body normal.
struct InsideHit {
  int vertex;
  double depth;       // -signed distance (negative for a near miss outside)
  Vec3 surface;       // closest body point, pushed out by the offset
  Vec3 normal;        // body normal there
  bool overlap;       // the closest body point lies inside another part (see InsideTest::way_out)
};

// A covered body vertex outside G (§5.3, second case): the point of G closest to it (Eq. 1,
// barycentric in a garment triangle) is to move onto it, pushed out along its normal.
struct CoverHit {
  int body_vertex;
  int triangle;
  Vec3 bary;
  Vec3 target;
  bool penetrating;
};

// What the tests found at one position of G: garment vertices inside the body, covered body
// vertices outside G, points of G through another layer of it. The counts are of real
// penetrations (hits also hold near misses).
struct Detections {
  std::vector<InsideHit> inside;
  int inside_count = 0;
  std::vector<CoverHit> outside;
  int outside_count = 0;
  std::vector<CrossingHit> crossing;
  int crossing_count = 0;
  // Edges of G through the body and of the body through G (edge_contact.h), tested only in a
  // pass whose vertex tests found nothing; edge_count counts both.
  std::vector<EdgeContact> edge;
  int edge_count = 0;
  int body_edge_count = 0;
  bool edges_tested = false;   // whether the counts above are of the positions last detected at
};

// Wall-clock laps into report fields (ms).
struct LapTimer {
  std::chrono::steady_clock::time_point t = std::chrono::steady_clock::now();
  void lap(double& into) {
    const auto now = std::chrono::steady_clock::now();
    into += std::chrono::duration<double, std::milli>(now - t).count();
    t = now;
  }
};

// One call's inputs, fixed through its passes.
struct AdjustCall {
  const MatX3& start;
  const TriMesh& body;
  const InsideTest& body_inside;
  const MatX3& body_normals;
  const AdjustOptions& options;
  AdjustReport& report;
  double margin;   // near misses within this (half the offset) are constrained too
  double cell;     // cell of the movement grid (see MovementGrid in penetration.cpp)
  const BodyOuterSurface* outer;   // may be null: nothing buried
  const TriangleBvh& body_bvh() const { return body_inside.bvh(); }
  bool buried_vertex(int v) const { return outer && outer->vertex_buried(v); }
  // Buried body triangles (flags), which the edge tests skip; null when none.
  const char* buried_triangles() const { return outer ? outer->triangle_skip() : nullptr; }
};

struct AdjustState {
  // The call it was made for: a call with the same start, body (same vertex storage) and
  // options starts from this state (an edit of the loading regions or of girth targets).
  MatX3 start;
  const double* body_data = nullptr;
  Eigen::Index body_rows = 0;
  double search_radius_m = 0, cover_distance_m = 0, cover_depth_m = 0, offset_m = 0;
  bool resolve_self_crossings = true;
  bool resolve_edge_contacts = false, edge_contact_passes = true;
  const BodyOuterSurface* outer = nullptr;   // the call's (AdjustCall::outer)
  bool matches(const MatX3& s, const TriMesh& body, const AdjustOptions& o) const {
    return body_data == body.V.data() && body_rows == body.V.rows() &&
           search_radius_m == o.search_radius_m && cover_distance_m == o.cover_distance_m &&
           cover_depth_m == o.cover_depth_m && offset_m == o.offset_m &&
           resolve_self_crossings == o.resolve_self_crossings &&
           resolve_edge_contacts == o.resolve_edge_contacts &&
           edge_contact_passes == o.edge_contact_passes && start.rows() == s.rows() &&
           start == s;
  }

  // Of the start, before the first solve: all that depends on the start and the body alone.
  std::vector<ClosestPoint> start_closest;
  std::vector<double> side;     // outward side of G's faces (+1: along the face normal)
  MatX3 outward;                // matching normals (§5.2, smoothed), turned outward
  MatchingPairs pairs;
  Detections start_found;

  // Pass after pass; at the end of a call, what made its result penetration-free.
  Detections found;
  std::vector<SurfaceConstraint> pen, cover, apart;   // accumulate over passes (§5.3)
  std::vector<int> pen_of, cover_of;                  // garment / body vertex -> its constraint
  std::unordered_map<long long, int> apart_of;        // CrossingHit::key -> its constraint
  std::vector<SurfaceConstraint> edge;                // edge contacts (edge_contact.h) ...
  std::unordered_map<long long, int> edge_of;         // ... and EdgeContact::key -> its constraint

  // Memory of the incremental tests: a pass tests again only what G's move can have changed.
  VecX last_sd;          // inside: signed distance of each garment vertex where last tested ...
  MatX3 last_x;          // ... and where that was
  TriangleBvh garment_bvh;          // outside: G (refit every pass) ...
  MatX3 face_normal;                // ... its outward face normals
  std::vector<int> candidates;      // body vertices near G
  std::vector<double> slack;        // how far G may move before a candidate needs testing again
  MatX3 detected_at;                // G where the outside tests last ran
  std::vector<EdgeCrossing> crossings;   // G through itself ...
  MatX3 crossings_at;                    // ... and where those were found
  std::vector<Eigen::Vector2i> garment_edges;   // what the edge tests walk ...
  double longest_body_edge = 0;                  // ... and how near the body they may cross it
  std::vector<int> body_side_edge;               // ... and the body's edges (side_edge_ids)
  std::vector<int> face_start, faces;   // faces of G around each vertex (CSR), for the final step
  // Edges and faces of G that the edge tests found apart from the body by a clearance
  // (edge_contact.h), less how far their vertices have moved since (clearance_at: G then).
  std::vector<double> edge_clearance, face_clearance;
  MatX3 clearance_at;

  // Scratch of the passes, sized by G and restored after use.
  std::vector<int> hit_of, seen, queue;
  VecX vertex_shift;
};

}  // namespace gf
