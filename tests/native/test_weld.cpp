// Welding multi-piece garments at coincident boundary vertices (paper §6).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <map>

#include "weld.h"
#include "test_meshes.h"

namespace {

using gf::MatX3;
using gf::TriMesh;

constexpr double kPi = 3.14159265358979323846;

// Columns c0..c1 (inclusive) of a tube of n columns and `rings` rings, as its own piece.
TriMesh tube_strip(int n, int rings, int c0, int c1, double x_offset = 0) {
  const int cols = c1 - c0 + 1;
  TriMesh m;
  m.V.resize(cols * rings, 3);
  for (int r = 0; r < rings; ++r)
    for (int c = 0; c < cols; ++c) {
      const double a = 2 * kPi * (c0 + c) / n;
      m.V.row(r * cols + c) << x_offset + 0.2 * std::cos(a), 0.1 * r, 0.2 * std::sin(a);
    }
  m.F.resize(2 * (cols - 1) * (rings - 1), 3);
  int f = 0;
  for (int r = 0; r + 1 < rings; ++r)
    for (int c = 0; c + 1 < cols; ++c) {
      const int a = r * cols + c, b = a + 1, d = a + cols, e = b + cols;
      m.F.row(f++) << a, d, b;
      m.F.row(f++) << b, d, e;
    }
  return m;
}


// Edge -> number of faces using it.
std::map<std::pair<int, int>, int> edge_use(const gf::MatX3i& F) {
  std::map<std::pair<int, int>, int> use;
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = F(f, k), j = F(f, (k + 1) % 3);
      ++use[{std::min(i, j), std::max(i, j)}];
    }
  return use;
}

TEST(Weld, SplitTubeClosesIntoATube) {
  const int n = 32, rings = 6;
  const TriMesh g = gf::test::concat(tube_strip(n, rings, 0, n / 2), tube_strip(n, rings, n / 2, n));
  const gf::Welded w = gf::weld_boundaries(g);
  EXPECT_EQ(w.seams, 2 * rings);
  ASSERT_EQ(w.mesh.V.rows(), n * rings);
  EXPECT_EQ(w.mesh.F.rows(), g.F.rows());
  const auto use = edge_use(w.mesh.F);
  int boundary = 0;
  for (const auto& [e, count] : use) {
    EXPECT_LE(count, 2);
    if (count == 1) {
      ++boundary;   // only the two end rings stay open
      const double y0 = w.mesh.V(e.first, 1), y1 = w.mesh.V(e.second, 1);
      const bool bottom = y0 == 0 && y1 == 0;
      const bool top = std::abs(y0 - 0.5) < 1e-12 && std::abs(y1 - 0.5) < 1e-12;
      EXPECT_TRUE(bottom || top);
    }
  }
  EXPECT_EQ(boundary, 2 * n);
  // A tube: Euler characteristic V - E + F = 0.
  EXPECT_EQ(w.mesh.V.rows() - int(use.size()) + w.mesh.F.rows(), 0);

  // Unwelding restores the input, and moved seams move together.
  EXPECT_LT((gf::unweld(w, w.mesh.V) - g.V).cwiseAbs().maxCoeff(), 1e-12);
  MatX3 moved = w.mesh.V;
  moved.col(0) *= 1.5;
  const MatX3 back = gf::unweld(w, moved);
  for (int i = 0; i < g.V.rows(); ++i)
    for (int j = i + 1; j < g.V.rows(); ++j)
      if ((g.V.row(i) - g.V.row(j)).norm() < 1e-9) {
        EXPECT_EQ((back.row(i) - back.row(j)).norm(), 0.0);
      }
  EXPECT_THROW(gf::unweld(w, MatX3::Zero(3, 3)), gf::Error);
}

TEST(Weld, SeparatePiecesGetNoSeams) {
  const TriMesh g = gf::test::concat(tube_strip(16, 4, 0, 16, -1.0), tube_strip(16, 4, 0, 16, 1.0));
  const gf::Welded w = gf::weld_boundaries(g);
  // Each strip closes on itself (column 16 = column 0): those are seams of one piece.
  EXPECT_EQ(w.seams, 2 * 4);
  const TriMesh h = gf::test::concat(tube_strip(16, 4, 0, 15, -1.0), tube_strip(16, 4, 0, 15, 1.0));
  const gf::Welded wh = gf::weld_boundaries(h);
  EXPECT_EQ(wh.seams, 0);
  EXPECT_EQ(wh.mesh.V, h.V);
  EXPECT_EQ(wh.mesh.F, h.F);
}

TEST(Weld, ToleranceDecides) {
  const TriMesh a = tube_strip(32, 4, 0, 16), b0 = tube_strip(32, 4, 16, 32);
  TriMesh b = b0;
  b.V.col(1).array() += 2e-5;   // farther than the default 1e-5 m
  EXPECT_EQ(gf::weld_boundaries(gf::test::concat(a, b)).seams, 0);
  b.V.col(1) = b0.V.col(1).array() + 4e-6;   // within it
  const gf::Welded w = gf::weld_boundaries(gf::test::concat(a, b));
  EXPECT_EQ(w.seams, 8);
  EXPECT_THROW(gf::weld_boundaries(a, 0.0), gf::Error);
}

TEST(Weld, InteriorVerticesAreNotWelded) {
  // A lone triangle whose corner touches an interior vertex of a strip stays apart.
  const TriMesh strip = tube_strip(32, 5, 0, 8);   // vertex 2 * 9 + 4 is interior
  TriMesh tri;
  tri.V.resize(3, 3);
  tri.V.row(0) = strip.V.row(2 * 9 + 4);
  tri.V.row(1) = tri.V.row(0) + Eigen::RowVector3d(0, 0, 0.3);
  tri.V.row(2) = tri.V.row(0) + Eigen::RowVector3d(0.3, 0, 0.3);
  tri.F.resize(1, 3);
  tri.F << 0, 1, 2;
  EXPECT_EQ(gf::weld_boundaries(gf::test::concat(strip, tri)).seams, 0);
}

TEST(Weld, CollapsedFacesAreDropped) {
  TriMesh m;   // a sliver whose two corners coincide within the tolerance
  m.V.resize(4, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1e-6, 0, 0, 1, 0;
  m.F.resize(2, 3);
  m.F << 0, 1, 2, 0, 2, 3;
  const gf::Welded w = gf::weld_boundaries(m);
  EXPECT_EQ(w.seams, 1);
  ASSERT_EQ(w.mesh.F.rows(), 1);
  EXPECT_EQ(w.face_to_welded[0], -1);
  EXPECT_EQ(w.face_to_welded[1], 0);
}

}  // namespace
