// TriangleBvh against brute force on procedural meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include "bvh.h"
#include "test_meshes.h"

namespace {

using gf::Vec3;


// Random triangle soup with a few degenerate (zero-area) triangles mixed in.
gf::TriMesh make_soup(int n, std::mt19937& rng) {
  std::uniform_real_distribution<double> u(-1, 1), s(-0.15, 0.15);
  gf::TriMesh m;
  m.V.resize(3 * n, 3);
  m.F.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    const Vec3 c(u(rng), u(rng), u(rng));
    Vec3 a = c + Vec3(s(rng), s(rng), s(rng)), b = c + Vec3(s(rng), s(rng), s(rng)),
         d = c + Vec3(s(rng), s(rng), s(rng));
    if (i % 17 == 0) d = 0.5 * (a + b);   // collinear
    if (i % 23 == 0) b = d = a;           // a point
    m.V.row(3 * i) = a;
    m.V.row(3 * i + 1) = b;
    m.V.row(3 * i + 2) = d;
    m.F.row(i) = Eigen::Vector3i(3 * i, 3 * i + 1, 3 * i + 2).transpose();
  }
  return m;
}

Vec3 corner(const gf::TriMesh& m, int f, int k) { return m.V.row(m.F(f, k)); }

double brute_distance(const gf::TriMesh& m, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  Vec3 q, b;
  for (int f = 0; f < m.F.rows(); ++f)
    best = std::min(best, gf::closest_point_on_triangle(p, corner(m, f, 0), corner(m, f, 1),
                                                       corner(m, f, 2), q, b));
  return std::sqrt(best);
}

// Brute-force ray/triangle intersections by solving the 3x3 system directly.
std::vector<double> brute_line(const gf::TriMesh& m, const Vec3& o, const Vec3& d) {
  std::vector<double> t;
  for (int f = 0; f < m.F.rows(); ++f) {
    const Vec3 a = corner(m, f, 0), b = corner(m, f, 1), c = corner(m, f, 2);
    Eigen::Matrix3d A;
    A << b - a, c - a, -d;
    if (std::abs(A.determinant()) < 1e-12) continue;
    const Vec3 x = A.partialPivLu().solve(o - a);
    if (x[0] >= 0 && x[1] >= 0 && x[0] + x[1] <= 1) t.push_back(x[2]);
  }
  std::sort(t.begin(), t.end());
  return t;
}

TEST(ClosestPointOnTriangle, RegionsAndDegenerates) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  Vec3 q, bary;
  EXPECT_NEAR(gf::closest_point_on_triangle(Vec3(0.2, 0.3, 2), a, b, c, q, bary), 4, 1e-12);
  EXPECT_NEAR((bary - Vec3(0.5, 0.2, 0.3)).norm(), 0, 1e-12);
  gf::closest_point_on_triangle(Vec3(2, 2, 0), a, b, c, q, bary);   // edge b-c
  EXPECT_EQ(bary[0], 0);
  EXPECT_NEAR((q - Vec3(0.5, 0.5, 0)).norm(), 0, 1e-12);
  gf::closest_point_on_triangle(Vec3(-1, -1, 0), a, b, c, q, bary);   // vertex a
  EXPECT_EQ(bary, Vec3(1, 0, 0));
  // Collinear and point triangles give finite answers on their segment / point.
  const double d1 = gf::closest_point_on_triangle(Vec3(0.5, 1, 0), a, b, Vec3(0.5, 0, 0), q, bary);
  EXPECT_NEAR(d1, 1, 1e-12);
  EXPECT_TRUE(bary.allFinite());
  EXPECT_NEAR(bary.sum(), 1, 1e-12);
  const double d2 = gf::closest_point_on_triangle(Vec3(0, 0, 3), a, a, a, q, bary);
  EXPECT_NEAR(d2, 9, 1e-12);
  EXPECT_TRUE(bary.allFinite());
}

TEST(TriangleBvh, ClosestMatchesBruteForce) {
  std::mt19937 rng(7);
  const gf::TriMesh m = make_soup(600, rng);
  const gf::TriangleBvh bvh(m);
  std::uniform_real_distribution<double> u(-1.5, 1.5);
  for (int i = 0; i < 400; ++i) {
    const Vec3 p(u(rng), u(rng), u(rng));
    const gf::ClosestPoint c = bvh.closest(p);
    ASSERT_GE(c.triangle, 0);
    EXPECT_NEAR(c.distance, brute_distance(m, p), 1e-12);
    EXPECT_NEAR((c.point - p).norm(), c.distance, 1e-12);
    // The barycentrics reproduce the point.
    const Vec3 r = c.bary[0] * corner(m, c.triangle, 0) + c.bary[1] * corner(m, c.triangle, 1) +
                   c.bary[2] * corner(m, c.triangle, 2);
    EXPECT_NEAR((r - c.point).norm(), 0, 1e-9);
    EXPECT_NEAR(c.bary.sum(), 1, 1e-12);
    EXPECT_GE(c.bary.minCoeff(), 0);
  }
  // Radius-limited search.
  const Vec3 far(10, 0, 0);
  EXPECT_EQ(bvh.closest(far, 1.0).triangle, -1);
  EXPECT_GE(bvh.closest(far, 20.0).triangle, 0);
}

TEST(TriangleBvh, RefitFollowsMovedVertices) {
  std::mt19937 rng(3);
  gf::TriMesh m = make_soup(300, rng);
  gf::TriangleBvh bvh(m);
  m.V *= 2.0;
  m.V.col(0).array() += 0.7;
  bvh.refit(m.V);
  std::uniform_real_distribution<double> u(-3, 3);
  for (int i = 0; i < 100; ++i) {
    const Vec3 p(u(rng), u(rng), u(rng));
    EXPECT_NEAR(bvh.closest(p).distance, brute_distance(m, p), 1e-12);
  }
  EXPECT_THROW(bvh.refit(gf::MatX3::Zero(5, 3)), gf::Error);
}

TEST(TriangleBvh, RaycastAndLineHitsMatchBruteForce) {
  std::mt19937 rng(11);
  const gf::TriMesh m = make_soup(500, rng);
  const gf::TriangleBvh bvh(m);
  std::uniform_real_distribution<double> u(-1.2, 1.2);
  std::vector<gf::RayHit> hits;
  int total = 0;
  for (int i = 0; i < 200; ++i) {
    const Vec3 o(u(rng), u(rng), u(rng));
    const Vec3 d = Vec3(u(rng), u(rng), u(rng)) * 3;   // not unit
    const Vec3 dn = d.normalized();
    const std::vector<double> ref = brute_line(m, o, dn);
    bvh.line_hits(o, d, hits);
    ASSERT_EQ(hits.size(), ref.size());
    for (size_t k = 0; k < ref.size(); ++k) {
      EXPECT_NEAR(hits[k].t, ref[k], 1e-9);
      const Vec3 x = o + hits[k].t * dn;
      const int f = hits[k].triangle;
      const Vec3 r = hits[k].bary[0] * corner(m, f, 0) + hits[k].bary[1] * corner(m, f, 1) +
                     hits[k].bary[2] * corner(m, f, 2);
      EXPECT_NEAR((r - x).norm(), 0, 1e-9);
    }
    total += int(ref.size());
    // First hit with t >= 0.
    const auto first = std::lower_bound(ref.begin(), ref.end(), 0.0);
    const gf::RayHit h = bvh.raycast(o, d);
    if (first == ref.end()) {
      EXPECT_EQ(h.triangle, -1);
    } else {
      ASSERT_GE(h.triangle, 0);
      EXPECT_NEAR(h.t, *first, 1e-9);
      if (*first > 1e-6) {
        EXPECT_EQ(bvh.raycast(o, d, *first * 0.5).triangle, -1);
      }
    }
  }
  EXPECT_GT(total, 50);   // the test exercised real hits
  EXPECT_THROW(bvh.raycast(Vec3::Zero(), Vec3::Zero()), gf::Error);
}

TEST(TriangleBvh, LineThroughSharedEdgeCountsOnce) {
  const gf::TriMesh sphere = gf::test::uv_sphere(1.0, 12, 16);
  const gf::TriangleBvh bvh(sphere);
  std::vector<gf::RayHit> hits;
  // Through the poles: every hit is at a vertex shared by 16 triangles.
  bvh.line_hits(Vec3(0, 0, 0), Vec3(0, 1, 0), hits);
  ASSERT_EQ(hits.size(), 2u);
  EXPECT_NEAR(hits[0].t, -1, 1e-12);
  EXPECT_NEAR(hits[1].t, 1, 1e-12);
  // Through ring vertices / edges.
  for (int s = 0; s < 16; ++s) {
    const Vec3 v = sphere.V.row(1 + 3 * 16 + s);
    bvh.line_hits(Vec3::Zero(), v, hits);
    EXPECT_EQ(hits.size(), 2u);
  }
}

TEST(TriangleBvh, TrianglesNearIsASupersetOfExact) {
  std::mt19937 rng(5);
  const gf::TriMesh m = make_soup(400, rng);
  const gf::TriangleBvh bvh(m);
  std::uniform_real_distribution<double> u(-1, 1);
  std::vector<int> near;
  for (int i = 0; i < 50; ++i) {
    const Vec3 p(u(rng), u(rng), u(rng));
    const double r = 0.2;
    bvh.triangles_near(p, r, near);
    std::sort(near.begin(), near.end());
    Vec3 q, b;
    for (int f = 0; f < m.F.rows(); ++f) {
      const double d2 = gf::closest_point_on_triangle(p, corner(m, f, 0), corner(m, f, 1),
                                                      corner(m, f, 2), q, b);
      if (d2 <= r * r) {
        EXPECT_TRUE(std::binary_search(near.begin(), near.end(), f));
      }
    }
    EXPECT_LT(near.size(), size_t(m.F.rows()));
  }
}

TEST(TriangleBvh, BadInputThrowsAndEmptyIsEmpty) {
  gf::TriMesh m;
  m.V = gf::MatX3::Zero(3, 3);
  m.F.resize(1, 3);
  m.F << 0, 1, 3;
  EXPECT_THROW(gf::TriangleBvh{m}, gf::Error);
  m.F << 0, 1, 2;
  m.V(1, 1) = std::nan("");
  EXPECT_THROW(gf::TriangleBvh{m}, gf::Error);
  const gf::TriangleBvh empty;
  EXPECT_TRUE(empty.empty());
  EXPECT_EQ(empty.closest(Vec3::Zero()).triangle, -1);
  EXPECT_EQ(empty.raycast(Vec3::Zero(), Vec3(1, 0, 0)).triangle, -1);
}

}  // namespace
