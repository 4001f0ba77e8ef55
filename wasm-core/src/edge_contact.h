// Contact by edges: where G and the body cross between their vertices, which the vertex tests
// of §5.3 cannot see. An edge of G through the body with both ends outside it (a finger, an
// ear, a nipple between two vertices of the cloth), or an edge of the body through a triangle
// of G (a nipple through a coarse face), and where the point of G at the crossing goes: out
// over the body feature. The adjustment turns these into constraints pass after pass
// (penetration.cpp) and finishes by moving what still crosses (settle_edge_contacts in
// edge_contact.cpp). Counted as docs/metrics.md counts body_crossing_edges.
#pragma once
#include <vector>

#include "inside_test.h"

namespace gf {

// A point of G (a vertex, a point of an edge or of a triangle: barycentric weights on up to
// three vertices) and where it goes. key: an edge a < b of G is a * nv + b; a triangle f of G
// that a body edge crosses is nv * nv + f.
struct EdgeContact {
  long long key;
  Eigen::Vector3i vertex;   // unused slots: -1
  Vec3 weight;
  Vec3 target;
  double move;              // how far the point has to go to the target
};

// What the edge tests read of the body (or the body and its under layers).
struct EdgeContactBody {
  const InsideTest& inside;
  const MatX3& normals;     // vertex normals of the body
  double offset;            // how far outside the body the point of G is put
  // Per body triangle, those not to test (buried inside another part: body_outer_surface.h);
  // null: all.
  const char* skip = nullptr;
  bool tested(int triangle) const { return !skip || !skip[triangle]; }
  // Optional: an id per side of each body triangle (3 t + k), one per edge, so that an edge
  // shared by two triangles is tested once per face of G.
  const std::vector<int>* side_edge = nullptr;
};

// The ids of EdgeContactBody::side_edge for a mesh's triangles.
std::vector<int> side_edge_ids(const MatX3i& F);

// How far apart an edge or a face of G and the body are at least, as far as the tests below
// report it (clearance): one that crosses nothing keeps crossing nothing until one of its
// vertices has moved that far, so the next pass need not test it again.
constexpr double kClearanceReach = 0.003;

// Edges of G (positions X) through the body, among `edges`, where `test` (per edge, may be
// null) allows. vertex_out: outward unit normals of G per vertex, at X. Appends one contact
// per edge that can be moved out (the largest move it needs) and returns the number of edges
// that cross the body (as docs/metrics.md counts them, over the edges tested). With
// `clearance` (per edge), writes each tested edge's distance to the body, at most
// kClearanceReach (0 where it crosses; a lower bound).
int garment_edges_through_body(const MatX3& X, const std::vector<Eigen::Vector2i>& edges,
                               const std::vector<char>* test, const MatX3& vertex_out,
                               const EdgeContactBody& body, std::vector<EdgeContact>& out,
                               std::vector<double>* clearance = nullptr);

// Edges of the body through triangles of G (positions X, faces F), among the faces `test` (per
// face, may be null) allows; face_out: G's outward unit face normals at X. Appends one contact
// per face of G (the largest move: its point at the crossing out over the body edge's outer
// end) and returns the number of body edges that cross G. With `clearance` (per face), writes
// each tested face's distance to the body's edges, at most kClearanceReach (0 where one crosses
// it; a lower bound).
int body_edges_through_garment(const MatX3& X, const MatX3i& F, const std::vector<char>* test,
                               const MatX3& face_out, const EdgeContactBody& body,
                               std::vector<EdgeContact>& out, std::vector<double>* clearance = nullptr);

// Distance between the segment p - q and the triangle (a, b, c), 0 where the segment touches
// or crosses it, at most `cap` (returned as soon as the triangle's plane shows it is that far).
double segment_triangle_clearance(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b,
                                  const Vec3& c, double cap);

// Outward unit normals of G at X per face (side: +1 along the face normal) and per vertex
// (area-weighted).
void outward_normals(const MatX3& X, const MatX3i& F, const std::vector<double>& side, MatX3& face_out,
                     MatX3& vertex_out);

}  // namespace gf
