// InsideTest: signed distance and winding numbers on closed, open and self-intersecting meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "inside_test.h"
#include "test_meshes.h"

namespace {

using gf::Vec3;

Vec3 corner(const gf::TriMesh& m, int f, int k) { return m.V.row(m.F(f, k)); }

TEST(InsideTest, WatertightSphereSignedDistance) {
  const gf::TriMesh sphere = gf::test::uv_sphere(1.0, 24, 32);
  const gf::InsideTest inside(sphere);
  EXPECT_TRUE(inside.watertight());
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> u(-1.6, 1.6);
  int checked = 0;
  for (int i = 0; i < 2000; ++i) {
    const Vec3 p(u(rng), u(rng), u(rng));
    const double r = p.norm();
    if (std::abs(r - 1) < 0.02) continue;   // the polygon sits inside the true sphere
    const double s = inside.signed_distance(p);
    EXPECT_EQ(s < 0, r < 1) << r;
    EXPECT_NEAR(std::abs(s), std::abs(r - 1), 0.02);
    // Exact sum is exact on a closed mesh; the far-field expansion stays within a few percent.
    if (i % 8 == 0) {
      EXPECT_NEAR(inside.winding_number_exact(p), r < 1 ? 1.0 : 0.0, 1e-9);
    }
    EXPECT_NEAR(inside.winding_number(p), r < 1 ? 1.0 : 0.0, 0.06);
    ++checked;
  }
  EXPECT_GT(checked, 1500);
  // Close to the surface, near vertices and edges (where the sign needs pseudo-normals).
  for (int v = 0; v < sphere.V.rows(); v += 7) {
    const Vec3 x = sphere.V.row(v);
    EXPECT_LT(inside.signed_distance(x * 0.999), 0);
    EXPECT_GT(inside.signed_distance(x * 1.001), 0);
  }
}

TEST(InsideTest, SphereWithHoleUsesWindingNumber) {
  gf::TriMesh sphere = gf::test::uv_sphere(1.0, 24, 32);
  // Cut out the triangles around the north pole: a hole of about 15 degrees.
  std::vector<int> keep;
  for (int f = 0; f < sphere.F.rows(); ++f) {
    const double y = (corner(sphere, f, 0) + corner(sphere, f, 1) + corner(sphere, f, 2))[1] / 3;
    if (y < 0.95) keep.push_back(f);
  }
  gf::TriMesh open;
  open.V = sphere.V;
  open.F.resize(int(keep.size()), 3);
  for (size_t i = 0; i < keep.size(); ++i) open.F.row(int(i)) = sphere.F.row(keep[i]);
  ASSERT_LT(open.F.rows(), sphere.F.rows());
  const gf::InsideTest inside(open);
  EXPECT_FALSE(inside.watertight());
  std::mt19937 rng(4);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  double max_err = 0;
  for (int i = 0; i < 1000; ++i) {
    const Vec3 p(u(rng), u(rng), u(rng));
    const double r = p.norm();
    const double w = inside.winding_number(p), we = inside.winding_number_exact(p);
    max_err = std::max(max_err, std::abs(w - we));
    if (std::abs(r - 1) < 0.03 || p[1] > 0.8) continue;   // away from the hole
    EXPECT_EQ(inside.signed_distance(p) < 0, r < 1);
  }
  EXPECT_LT(max_err, 0.06);
  // Just below the hole, inside the sphere: the winding number says inside (about 0.98).
  EXPECT_LT(inside.signed_distance(Vec3(0, 0.9, 0)), 0);
  EXPECT_GT(inside.signed_distance(Vec3(0, 1.3, 0)), 0);
}

TEST(InsideTest, SelfIntersectingUnionUsesWindingNearBuriedSheets) {
  // Two overlapping spheres in one watertight mesh: the part of each inside the other is buried.
  const gf::TriMesh a = gf::test::uv_sphere(1.0, 24, 32);
  gf::TriMesh m;
  m.V.resize(2 * a.V.rows(), 3);
  m.V << a.V, a.V.rowwise() + Eigen::RowVector3d(1.2, 0, 0);
  m.F.resize(2 * a.F.rows(), 3);
  m.F << a.F, a.F.array() + int(a.V.rows());
  const gf::InsideTest inside(m);
  EXPECT_TRUE(inside.watertight());
  EXPECT_GT(inside.buried_triangles(), 0);
  EXPECT_EQ(gf::InsideTest(a).buried_triangles(), 0);
  // Inside the first sphere, outside the second, nearest to the second's buried sheet.
  EXPECT_NEAR(inside.signed_distance(Vec3(0.1, 0, 0)), -0.1, 0.01);
  EXPECT_NEAR(inside.signed_distance(Vec3(0.1, 0.2, 0.1)), -(Vec3(0.1, 0.2, 0.1) - Vec3(1.2, 0, 0)).norm() + 1, 0.01);
  EXPECT_LT(inside.signed_distance(Vec3(0.6, 0, 0)), 0);    // inside both
  EXPECT_GT(inside.signed_distance(Vec3(0.6, 1.2, 0)), 0);  // outside both, above the overlap
  EXPECT_GT(inside.signed_distance(Vec3(-1.1, 0, 0)), 0);

  // The way out of a point inside both: not onto the first sphere's buried sheet 0.15 away,
  // but to the rim where the two surfaces cross (x = 0.6, radius 0.8), outside the union.
  const Vec3 deep(0.85, 0, 0);
  gf::ClosestPoint plain;
  inside.signed_distance(deep, &plain);
  EXPECT_TRUE(inside.buried(plain.triangle));
  EXPECT_NEAR(plain.distance, 0.15, 0.01);
  const gf::ClosestPoint out = inside.closest_exposed(deep);
  ASSERT_GE(out.triangle, 0);
  EXPECT_FALSE(inside.buried(out.triangle));
  EXPECT_NEAR(out.distance, std::hypot(0.25, 0.8), 0.03);
  EXPECT_NEAR(out.point.x(), 0.6, 0.05);
  // Where nothing is buried it is the plain closest point.
  const gf::InsideTest one(a);
  EXPECT_EQ(one.closest_exposed(Vec3(0.3, 0, 0)).distance, one.bvh().closest(Vec3(0.3, 0, 0)).distance);
}

TEST(InsideTest, DegenerateFacesGiveNoNaN) {
  gf::TriMesh sphere = gf::test::uv_sphere(1.0, 8, 10);
  // Collapse one edge's worth: duplicate a vertex position into a neighbour.
  sphere.V.row(sphere.F(5, 1)) = sphere.V.row(sphere.F(5, 0));
  const gf::InsideTest inside(sphere);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-1.3, 1.3);
  for (int i = 0; i < 300; ++i) {
    const Vec3 p(u(rng), u(rng), u(rng));
    EXPECT_TRUE(std::isfinite(inside.signed_distance(p)));
    EXPECT_TRUE(std::isfinite(inside.winding_number(p)));
  }
}

}  // namespace
