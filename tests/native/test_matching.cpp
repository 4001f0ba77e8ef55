// Matching pairs (paper §5.2): smoothed normals, Eq. 6 against a brute force search, Eq. 7
// correctness, Eq. 8 weights.
#include <gtest/gtest.h>

#include <cmath>

#include "laplacian.h"
#include "matching.h"
#include "test_meshes.h"

namespace {

using gf::MatX3;
using gf::Vec3;


// A flat sheet in the xz plane (normal +Y) with a sinusoidal ruffle of the given amplitude.
gf::TriMesh ruffled_sheet(int n, double size, double amplitude, double wavelength) {
  gf::TriMesh m;
  m.V.resize((n + 1) * (n + 1), 3);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) {
      const double x = size * i / n, z = size * j / n;
      m.V.row(i * (n + 1) + j) << x, amplitude * std::sin(2 * M_PI * x / wavelength), z;
    }
  m.F.resize(2 * n * n, 3);
  int f = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + n + 1;
      m.F.row(f++) << a, a + 1, b + 1;
      m.F.row(f++) << a, b + 1, b;
    }
  return m;
}

double closest_on_triangle_brute(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                                 Vec3& q, Vec3& bary) {
  // Dense sampling of the triangle is enough for a reference at test tolerance.
  double best = 1e30;
  const int n = 60;
  for (int i = 0; i <= n; ++i)
    for (int j = 0; i + j <= n; ++j) {
      const double u = double(i) / n, v = double(j) / n, w = 1 - u - v;
      const Vec3 x = w * a + u * b + v * c;
      const double d = (x - p).squaredNorm();
      if (d < best) best = d, q = x, bary = Vec3(w, u, v);
    }
  return best;
}

TEST(Matching, SmoothedNormalsIgnoreRuffles) {
  const gf::TriMesh sheet = ruffled_sheet(40, 1.0, 0.01, 0.1);   // 4 edges per wavelength
  const MatX3 raw = gf::vertex_normals(sheet.V, sheet.F);
  const MatX3 smooth = gf::CurvatureFlow(sheet, 2.0).smoothed_normals(sheet.V, 5);
  double raw_dev = 0, smooth_dev = 0;
  int count = 0;
  for (int i = 0; i < sheet.V.rows(); ++i) {
    const double x = sheet.V(i, 0), z = sheet.V(i, 2);
    if (x < 0.2 || x > 0.8 || z < 0.2 || z > 0.8) continue;   // away from the open border
    raw_dev += std::acos(std::clamp(raw(i, 1), -1.0, 1.0));
    smooth_dev += std::acos(std::clamp(smooth(i, 1), -1.0, 1.0));
    ++count;
  }
  raw_dev /= count;
  smooth_dev /= count;
  EXPECT_GT(raw_dev, 0.15);                // the ruffle tilts normals by up to 0.5 rad
  EXPECT_LT(smooth_dev, 0.25 * raw_dev);   // the smoothed copy's are close to +Y
  for (int i = 0; i < smooth.rows(); ++i) EXPECT_NEAR(smooth.row(i).norm(), 1.0, 1e-9);
}


// Eq. 6 by brute force: the closest point of every triangle within the radius, scored.
double best_score(const gf::TriMesh& body, const MatX3& bn, const Vec3& v, const Vec3& ng,
                  double radius) {
  double best = 1e30;
  for (int f = 0; f < body.F.rows(); ++f) {
    Vec3 q, bary;
    const double d2 = closest_on_triangle_brute(v, body.V.row(body.F(f, 0)), body.V.row(body.F(f, 1)),
                                                body.V.row(body.F(f, 2)), q, bary);
    if (std::sqrt(d2) > radius) continue;
    Vec3 nh = Vec3::Zero();
    for (int k = 0; k < 3; ++k) nh += bary[k] * bn.row(body.F(f, k)).transpose();
    nh.normalize();
    best = std::min(best, std::sqrt(d2) * std::exp(std::abs(1 - nh.dot(ng))));
  }
  return best;
}

TEST(Matching, Eq6PrefersTheSurfaceFacingLikeTheGarment) {
  // An "arm" (sphere B) next to a "torso" (sphere A); garment vertices in the gap, nearer A.
  const gf::TriMesh body = gf::test::concat(gf::test::uv_sphere(0.1, 12, 16), gf::test::uv_sphere(0.1, 12, 16, Vec3(0.25, 0, 0)));
  const MatX3 bn = gf::vertex_normals(body.V, body.F);
  const gf::TriangleBvh bvh(body);
  gf::TriMesh garment;
  garment.V.resize(3, 3);
  garment.V << 0.12, 0, 0, 0.12, 0.01, 0, 0.12, 0, 0.01;
  garment.F.resize(1, 3);
  garment.F << 0, 1, 2;
  const gf::VecX t = gf::VecX::Ones(body.V.rows());
  for (int sign = -1; sign <= 1; sign += 2) {
    MatX3 gn(3, 3);
    gn.rowwise() = Vec3(sign, 0, 0).transpose();
    const gf::MatchingPairs mp = gf::match_garment_to_body(garment, gn, body, bn, bvh, t, 0.05);
    for (int i = 0; i < 3; ++i) {
      ASSERT_GE(mp.triangle[i], 0);
      const Vec3 v = garment.V.row(i), p = mp.point.row(i);
      // Facing +X like A's surface there: A (x ~ 0.1); facing -X like B's: B (x ~ 0.15).
      if (sign > 0) {
        EXPECT_LT(p.x(), 0.105) << i;
      } else {
        EXPECT_GT(p.x(), 0.145) << i;
      }
      Vec3 nh = Vec3::Zero();
      for (int k = 0; k < 3; ++k) nh += mp.bary(i, k) * bn.row(body.F(mp.triangle[i], k)).transpose();
      nh.normalize();
      const double score = (p - v).norm() * std::exp(std::abs(1 - nh.dot(Vec3(gn.row(i)))));
      EXPECT_LE(score, best_score(body, bn, v, gn.row(i), 0.05) * (1 + 1e-3) + 1e-6) << i;
      // Barycentrics reproduce the point.
      Vec3 re = Vec3::Zero();
      for (int k = 0; k < 3; ++k) re += mp.bary(i, k) * body.V.row(body.F(mp.triangle[i], k)).transpose();
      EXPECT_LT((re - p).norm(), 1e-9);
    }
  }
}

TEST(Matching, Eq6MatchesBruteForceOnASphere) {
  const gf::TriMesh body = gf::test::uv_sphere(0.1, 10, 14);
  const MatX3 bn = gf::vertex_normals(body.V, body.F);
  const gf::TriangleBvh bvh(body);
  const gf::TriMesh garment = gf::test::uv_sphere(0.115, 5, 7);
  MatX3 gn(garment.V.rows(), 3);
  for (int i = 0; i < garment.V.rows(); ++i) {
    const Vec3 radial = garment.V.row(i).normalized();
    gn.row(i) = (radial + 0.8 * radial.cross(Vec3(0.3, 1, 0.2)).normalized()).normalized().transpose();
  }
  const gf::VecX t = gf::VecX::Ones(body.V.rows());
  const gf::MatchingPairs mp = gf::match_garment_to_body(garment, gn, body, bn, bvh, t, 0.05);
  for (int i = 0; i < garment.V.rows(); ++i) {
    const Vec3 v = garment.V.row(i), p = mp.point.row(i), ng = gn.row(i);
    Vec3 nh = Vec3::Zero();
    for (int k = 0; k < 3; ++k) nh += mp.bary(i, k) * bn.row(body.F(mp.triangle[i], k)).transpose();
    nh.normalize();
    const double score = (p - v).norm() * std::exp(std::abs(1 - nh.dot(ng)));
    EXPECT_LE(score, best_score(body, bn, v, ng, 0.05) * (1 + 1e-3) + 1e-6) << i;
  }
}

TEST(Matching, CorrectnessFlagsAnInconsistentPair) {
  // Garment shell 1 cm off a sphere: every pair points radially inwards. One vertex faces
  // sideways, towards a small ball beside it, and is matched to it: its pair points across
  // its neighbours' (Eq. 7).
  const gf::TriMesh torso = gf::test::uv_sphere(0.1, 24, 32);
  const gf::TriMesh garment = gf::test::uv_sphere(0.11, 10, 12);
  const int odd = 30;
  const Vec3 v = garment.V.row(odd);
  const Vec3 tangent = v.normalized().cross(Vec3::UnitY()).normalized();
  const gf::TriMesh body = gf::test::concat(torso, gf::test::uv_sphere(0.01, 8, 10, v + 0.025 * tangent));
  const MatX3 bn = gf::vertex_normals(body.V, body.F);
  const gf::TriangleBvh bvh(body);
  MatX3 gn = gf::vertex_normals(garment.V, garment.F);
  gn.row(odd) = (-tangent).transpose();
  const gf::VecX t = gf::VecX::Ones(body.V.rows());
  const gf::MatchingPairs mp = gf::match_garment_to_body(garment, gn, body, bn, bvh, t, 0.05);
  ASSERT_GE(mp.triangle[odd], torso.F.rows());   // matched to the small ball
  const double mean_c = mp.c.mean();
  EXPECT_GT(mp.c[odd], 3 * mean_c);
  EXPECT_NEAR(mp.c[odd], 0.015, 0.003);   // all of its 1.5 cm pair is across
  // Eq. 8: lambda = t exp(1 - c / mean c); the odd one gets the least weight, consistent ones
  // up to e.
  for (int i = 0; i < garment.V.rows(); ++i) {
    EXPECT_NEAR(mp.t[i], 1.0, 1e-9);
    EXPECT_NEAR(mp.weight[i], std::exp(1 - mp.c[i] / mean_c), 1e-9);
    EXPECT_LE(mp.weight[i], std::exp(1.0) + 1e-12);
    if (i != odd) {
      EXPECT_GT(mp.weight[i], mp.weight[odd]);
    }
  }
  EXPECT_LT(mp.weight[odd], 0.1);
}

TEST(Matching, WeightsFollowTheLoadingCoefficientAndTheSearchRadius) {
  const gf::TriMesh body = gf::test::uv_sphere(0.1, 16, 24);
  const MatX3 bn = gf::vertex_normals(body.V, body.F);
  const gf::TriangleBvh bvh(body);
  gf::TriMesh garment = gf::test::uv_sphere(0.12, 8, 10);
  garment.V.row(0) = Vec3(0, 0.3, 0).transpose();   // far above the body: no candidate
  const MatX3 gn = gf::vertex_normals(garment.V, garment.F);
  gf::VecX t = gf::VecX::Zero(body.V.rows());
  for (int i = 0; i < body.V.rows(); ++i)
    if (body.V(i, 1) > 0.02) t[i] = 1.0;   // a loading region on the upper part
  const gf::MatchingPairs mp = gf::match_garment_to_body(garment, gn, body, bn, bvh, t, 0.05);
  EXPECT_EQ(mp.triangle[0], -1);
  EXPECT_EQ(mp.weight[0], 0.0);
  EXPECT_NEAR(mp.point.row(0).norm(), 0.1, 1e-3);   // the plain closest point, the north pole
  int upper = 0;
  for (int i = 1; i < garment.V.rows(); ++i) {
    const double y = garment.V(i, 1);
    if (y < -0.02) {
      EXPECT_EQ(mp.t[i], 0.0);
      EXPECT_EQ(mp.weight[i], 0.0);
    }
    if (y > 0.04) {
      EXPECT_GT(mp.weight[i], 0.0);
      ++upper;
    }
  }
  EXPECT_GT(upper, 5);
}

TEST(Matching, RejectsMismatchedInput) {
  const gf::TriMesh body = gf::test::uv_sphere(0.1, 8, 8);
  const MatX3 bn = gf::vertex_normals(body.V, body.F);
  const gf::TriangleBvh bvh(body);
  const gf::TriMesh garment = gf::test::uv_sphere(0.12, 6, 6);
  const MatX3 gn = gf::vertex_normals(garment.V, garment.F);
  const gf::VecX t = gf::VecX::Ones(body.V.rows());
  EXPECT_THROW(gf::match_garment_to_body(garment, gn.topRows(3), body, bn, bvh, t), gf::Error);
  EXPECT_THROW(gf::match_garment_to_body(garment, gn, body, bn, bvh, gf::VecX::Ones(3)), gf::Error);
  EXPECT_THROW(gf::match_garment_to_body(garment, gn, body, bn, gf::TriangleBvh(), t), gf::Error);
  EXPECT_THROW(gf::CurvatureFlow(garment, 0.5).smoothed_normals(garment.V, -1), gf::Error);
}

}  // namespace
