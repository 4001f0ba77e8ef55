// Procedural meshes shared by the native tests.
#pragma once
#include <cmath>
#include <vector>

#include "types.h"

namespace gf::test {

// The side faces of a tube of rings x segments vertices (ring i's vertex j at i * segments + j),
// two per quad, written into F from row f; returns the row after the last.
inline int tube_faces(MatX3i& F, int rings, int segments, int f = 0) {
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const int a = i * segments + j, b = i * segments + (j + 1) % segments;
      F.row(f++) << a, b, b + segments;
      F.row(f++) << a, b + segments, a + segments;
    }
  return f;
}

// UV sphere: watertight, counter-clockwise seen from outside.
inline TriMesh uv_sphere(double radius, int rings, int segments, const Vec3& centre = Vec3::Zero()) {
  TriMesh m;
  const int nv = 2 + (rings - 1) * segments;
  m.V.resize(nv, 3);
  m.V.row(0) = Vec3(0, radius, 0);
  m.V.row(nv - 1) = Vec3(0, -radius, 0);
  for (int r = 1; r < rings; ++r) {
    const double th = M_PI * r / rings;
    for (int s = 0; s < segments; ++s) {
      const double ph = 2 * M_PI * s / segments;
      m.V.row(1 + (r - 1) * segments + s) =
          radius * Vec3(std::sin(th) * std::cos(ph), std::cos(th), -std::sin(th) * std::sin(ph));
    }
  }
  std::vector<Eigen::Vector3i> f;
  auto id = [&](int r, int s) { return 1 + (r - 1) * segments + (s % segments); };
  for (int s = 0; s < segments; ++s) f.emplace_back(0, id(1, s), id(1, s + 1));
  for (int r = 1; r < rings - 1; ++r)
    for (int s = 0; s < segments; ++s) {
      f.emplace_back(id(r, s), id(r + 1, s), id(r + 1, s + 1));
      f.emplace_back(id(r, s), id(r + 1, s + 1), id(r, s + 1));
    }
  for (int s = 0; s < segments; ++s) f.emplace_back(nv - 1, id(rings - 1, s + 1), id(rings - 1, s));
  m.F.resize(int(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) m.F.row(int(i)) = f[i].transpose();
  m.V.rowwise() += centre.transpose();
  return m;
}

// Both meshes in one (b's vertices after a's).
inline TriMesh concat(const TriMesh& a, const TriMesh& b) {
  TriMesh m;
  m.V.resize(a.V.rows() + b.V.rows(), 3);
  m.V << a.V, b.V;
  m.F.resize(a.F.rows() + b.F.rows(), 3);
  m.F << a.F, (b.F.array() + int(a.V.rows())).matrix();
  return m;
}

}  // namespace gf::test
