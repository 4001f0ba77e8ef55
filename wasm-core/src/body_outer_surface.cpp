#include "body_outer_surface.h"

#include <algorithm>

namespace gf {

namespace {

// How far off its own sheet a vertex's winding number is read: well under any body part's
// thickness, well over the rounding of the positions.
constexpr double kProbe_m = 1e-4;

}  // namespace

BodyOuterSurface body_outer_surface(const TriMesh& mesh, const InsideTest& inside, const MatX3& normals) {
  const int nv = int(mesh.V.rows()), nf = int(mesh.F.rows());
  BodyOuterSurface out;
  out.buried_vertex.assign(size_t(nv), 0);
  out.buried_triangle.assign(size_t(nf), 0);
  if (inside.buried_triangles() == 0 || normals.rows() != nv) return out;
  // Only the corners of buried or cut triangles can be buried: the other triangles lie in
  // regions that the inside test found wholly outside every other part.
  std::vector<char> candidate(size_t(nv), 0);
  for (int f = 0; f < nf; ++f)
    if (inside.buried(f))
      for (int k = 0; k < 3; ++k) candidate[size_t(mesh.F(f, k))] = 1;
  for (int v = 0; v < nv; ++v) {
    if (!candidate[size_t(v)]) continue;
    const Vec3 probe = mesh.V.row(v) + kProbe_m * normals.row(v);
    if (inside.winding_number(probe) > 0.5) {
      out.buried_vertex[size_t(v)] = 1;
      ++out.buried_vertices;
    }
  }
  for (int f = 0; f < nf; ++f) {
    const bool all = out.buried_vertex[size_t(mesh.F(f, 0))] && out.buried_vertex[size_t(mesh.F(f, 1))] &&
                     out.buried_vertex[size_t(mesh.F(f, 2))];
    out.buried_triangle[size_t(f)] = all;
    out.buried_triangles += all;
  }
  return out;
}

}  // namespace gf
