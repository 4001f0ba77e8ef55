// The body's outer surface: where a skinned pose drives one part of the body into another (an
// arm into the torso, a thigh into the belly, a calf into the thigh in a squat), the skin of
// each part inside the other is buried. The cloth is fitted against what is left, the surface
// of the union of the parts: buried skin neither pulls the cloth onto itself nor counts as
// skin to cover, and cloth edges are tested against the outer triangles only (an edge through
// a buried triangle alone lies inside the body, where the vertex tests see it). The inside
// test stays the union's (InsideTest: a point inside any part is inside). docs/metrics.md.
#pragma once
#include <vector>

#include "inside_test.h"

namespace gf {

struct BodyOuterSurface {
  // Per vertex of the mesh: it lies inside another part of the body.
  std::vector<char> buried_vertex;
  // Per triangle: all three of its corners are buried (a triangle that the intersection
  // crosses keeps an exposed part and stays outer).
  std::vector<char> buried_triangle;
  int buried_vertices = 0;
  int buried_triangles = 0;
  bool any() const { return buried_triangles > 0; }
  // Flags for TriangleBvh::closest's skip, or null when nothing is buried.
  const char* triangle_skip() const { return any() ? buried_triangle.data() : nullptr; }
  bool vertex_buried(int v) const { return !buried_vertex.empty() && buried_vertex[size_t(v)]; }
};

// Once per body (and under layers). The candidates are the corners of the triangles `inside`
// finds buried or cut (InsideTest::buried); each is buried when the winding number of the
// mesh just outside its own sheet, along `normals`, says inside (about 1 there, 0 on the outer
// surface). A mesh that is not watertight has nothing buried.
// @param[in] mesh     #V by 3 positions, #F by 3 triangles: the body (and its under layers)
// @param[in] inside   InsideTest(mesh)
// @param[in] normals  #V by 3 unit vertex normals of mesh
BodyOuterSurface body_outer_surface(const TriMesh& mesh, const InsideTest& inside, const MatX3& normals);

}  // namespace gf
