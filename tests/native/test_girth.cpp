// Girth curves and ease constraints (paper §5.4) on procedural cylinders.
#include <gtest/gtest.h>

#include <cmath>

#include "girth.h"
#include "test_meshes.h"

namespace {

using gf::Plane;
using gf::SectionPoint;
using gf::TriMesh;
using gf::Vec3;

constexpr double kPi = 3.14159265358979323846;

// An open tube around the Y axis: `rings` rings from y0 to y1, `n` vertices per ring.
TriMesh tube(double radius, int n, int rings, double y0, double y1, double x_offset = 0) {
  TriMesh m;
  m.V.resize(n * rings, 3);
  for (int r = 0; r < rings; ++r)
    for (int j = 0; j < n; ++j) {
      const double a = 2 * kPi * j / n;
      m.V.row(r * n + j) << x_offset + radius * std::cos(a), y0 + (y1 - y0) * r / (rings - 1),
          radius * std::sin(a);
    }
  m.F.resize(2 * n * (rings - 1), 3);
  int f = 0;
  for (int r = 0; r + 1 < rings; ++r)
    for (int j = 0; j < n; ++j) {
      const int a = r * n + j, b = r * n + (j + 1) % n, c = a + n, d = b + n;
      m.F.row(f++) << a, c, b;
      m.F.row(f++) << b, c, d;
    }
  return m;
}


double polygon_length(const std::vector<Vec3>& p) {
  double l = 0;
  for (size_t i = 0; i < p.size(); ++i) l += (p[(i + 1) % p.size()] - p[i]).norm();
  return l;
}

Plane horizontal(double y, double x = 0) { return {Vec3(x, y, 0), Vec3(0, 1, 0)}; }

TEST(Girth, CylinderSectionHasCircumferenceLength) {
  const double r = 0.15;
  const TriMesh g = tube(r, 64, 10, 0.0, 1.0);
  const Plane plane = horizontal(0.43);
  const auto sec = gf::garment_section(g, plane);
  ASSERT_EQ(sec.size(), 128u);   // one point per crossed vertical and diagonal edge
  EXPECT_NEAR(gf::section_length_m(sec), 2 * kPi * r, 0.005 * 2 * kPi * r);
  for (const SectionPoint& sp : sec) {
    EXPECT_NEAR(sp.p.y(), 0.43, 1e-12);
    const Vec3 on_edge = (1 - sp.s) * g.V.row(sp.a).transpose() + sp.s * g.V.row(sp.b).transpose();
    EXPECT_LT((on_edge - sp.p).norm(), 1e-12);
  }
  const auto loops = gf::plane_sections(g, plane);
  ASSERT_EQ(loops.size(), 1u);
  EXPECT_TRUE(loops[0].closed);
  // Counter-clockwise about +Y (from +Z towards +X), starting at the front (+Z).
  EXPECT_NEAR(loops[0].points.front().p.z(), r, 1e-12);
  EXPECT_GT(sec[1].p.x(), sec[0].p.x());
}

TEST(Girth, PlaneThroughVerticesGivesOneCleanLoop) {
  const double r = 0.2;
  const int n = 48;
  const TriMesh g = tube(r, n, 9, 0.0, 1.0);   // rings at y = k / 8: exact in binary
  const auto loops = gf::plane_sections(g, horizontal(0.5));
  ASSERT_EQ(loops.size(), 1u);
  EXPECT_TRUE(loops[0].closed);
  ASSERT_EQ(loops[0].points.size(), size_t(n));   // each ring vertex once, no repeats
  EXPECT_NEAR(gf::section_length_m(loops[0].points), 2 * n * r * std::sin(kPi / n), 1e-9);
}

TEST(Girth, TiltedPlanePointsLieInThePlane) {
  const TriMesh g = tube(0.15, 40, 12, 0.0, 1.0);
  const Plane plane{Vec3(0, 0.5, 0), Vec3(0.2, 1, -0.3)};
  const auto sec = gf::garment_section(g, plane);
  ASSERT_GE(sec.size(), 40u);
  const Vec3 n = plane.normal.normalized();
  for (const SectionPoint& sp : sec) EXPECT_NEAR(n.dot(sp.p - plane.point), 0, 1e-12);
  // An ellipse of semi-axes r and longer: its perimeter exceeds the circle's.
  EXPECT_GT(gf::section_length_m(sec), 2 * kPi * 0.15 * 0.99);
}

TEST(Girth, SectionPicksTheLoopAroundThePlanePoint) {
  const TriMesh g = gf::test::concat(tube(0.1, 32, 5, 0, 1, -0.5), tube(0.1, 32, 5, 0, 1, 0.5));
  EXPECT_EQ(gf::plane_sections(g, horizontal(0.3)).size(), 2u);
  for (double x : {-0.5, 0.5, 0.3}) {
    const auto sec = gf::garment_section(g, horizontal(0.3, x));
    ASSERT_EQ(sec.size(), 64u);
    for (const SectionPoint& sp : sec) EXPECT_GT(sp.p.x() * x, 0.0) << "plane point x " << x;
  }
}

TEST(Girth, OpenPieceGivesOpenSection) {
  TriMesh half = tube(0.1, 32, 4, 0, 1);
  // Keep the faces of the first 16 spans of each ring: an open half-tube.
  TriMesh open;
  open.V = half.V;
  open.F.resize(0, 3);
  std::vector<Eigen::Vector3i> keep;
  for (int f = 0; f < half.F.rows(); ++f)
    if ((f / 2) % 32 < 16) keep.push_back(half.F.row(f).transpose());
  open.F.resize(int(keep.size()), 3);
  for (size_t i = 0; i < keep.size(); ++i) open.F.row(int(i)) = keep[i].transpose();
  const auto loops = gf::plane_sections(open, horizontal(0.4));
  ASSERT_EQ(loops.size(), 1u);
  EXPECT_FALSE(loops[0].closed);
  EXPECT_EQ(loops[0].points.size(), 33u);   // 17 vertical edges, 16 diagonals
}

TEST(Girth, PlaneMissingTheGarmentThrowsNoOverlap) {
  const TriMesh g = tube(0.15, 32, 5, 0, 1);
  const TriMesh body = tube(0.14, 32, 5, 0, 1);
  EXPECT_TRUE(gf::garment_section(g, horizontal(2.0)).empty());
  EXPECT_EQ(gf::body_girth_m(body, horizontal(2.0)), 0.0);
  gf::GirthTarget t;
  t.plane = horizontal(2.0);
  t.kind = gf::GirthTarget::ease;
  t.value_m = 0.04;
  try {
    gf::girth_constraints(g, body, t);
    FAIL() << "expected gf::Error";
  } catch (const gf::Error& e) {
    EXPECT_EQ(e.status, gf::Status::no_overlap);
    EXPECT_NE(std::string(e.what()).find("misses the garment"), std::string::npos);
  }
  EXPECT_THROW(gf::garment_section(g, Plane{Vec3(0, 0.5, 0), Vec3::Zero()}), gf::Error);
}

TEST(Girth, BSplineFitsACircle) {
  const double r = 0.3;
  std::vector<SectionPoint> sec;
  for (int j = 0; j < 200; ++j) {
    const double a = 2 * kPi * j / 200;
    sec.push_back({0, 1, 0.0, Vec3(r * std::cos(a), 1.0, r * std::sin(a))});
  }
  const gf::GirthCurve c = gf::fit_girth_curve(sec, 16);
  ASSERT_EQ(c.control.rows(), 16);
  ASSERT_EQ(c.parameter.size(), 200);
  EXPECT_NEAR(c.length_m, 2 * kPi * r, 1e-3 * 2 * kPi * r);
  const gf::MatX3 s = c.sample(400);
  for (int i = 0; i < s.rows(); ++i) {
    EXPECT_NEAR(Eigen::Vector2d(s(i, 0), s(i, 2)).norm(), r, 1e-3 * r);
    EXPECT_NEAR(s(i, 1), 1.0, 1e-9);
  }
  for (int j = 0; j < 200; j += 17)   // each point is reproduced at its own parameter
    EXPECT_LT((c.point_at(c.parameter[j]) - sec[j].p).norm(), 1e-3 * r);
  // The quadrature agrees with a fine polygon.
  std::vector<Vec3> fine;
  const gf::MatX3 f = c.sample(20000);
  for (int i = 0; i < f.rows(); ++i) fine.push_back(f.row(i).transpose());
  EXPECT_NEAR(c.length_m, polygon_length(fine), 1e-6);
  EXPECT_THROW(gf::fit_girth_curve(sec, 3), gf::Error);
}

TEST(Girth, EaseTargetAddsFourCentimetresOverTheBody) {
  const TriMesh g = tube(0.16, 64, 10, 0, 1);
  const TriMesh body = tube(0.15, 96, 10, 0, 1);
  gf::GirthTarget t;
  t.plane = horizontal(0.5123);
  t.kind = gf::GirthTarget::ease;
  t.value_m = 0.04;
  const double body_girth = gf::body_girth_m(body, t.plane);
  EXPECT_NEAR(body_girth, 2 * kPi * 0.15, 0.005 * 2 * kPi * 0.15);
  const auto cs = gf::girth_constraints(g, body, t);
  const auto sec = gf::garment_section(g, t.plane);
  ASSERT_EQ(cs.size(), sec.size());
  std::vector<Vec3> targets;
  for (const auto& c : cs) {
    EXPECT_EQ(c.lambda, 5.0);
    EXPECT_NEAR(c.weight.sum(), 1.0, 1e-12);
    EXPECT_GE(c.vertex[0], 0);
    EXPECT_NEAR(c.target.y(), 0.5123, 1e-9);   // the target curve stays in the plane
    targets.push_back(c.target);
  }
  EXPECT_NEAR(polygon_length(targets), body_girth + 0.04, 1e-3);
  // The garment was 6.3 cm over the body: the loop tightens, staying centred.
  EXPECT_LT(polygon_length(targets), gf::section_length_m(sec));
  for (const Vec3& p : targets)
    EXPECT_NEAR(Eigen::Vector2d(p.x(), p.z()).norm(), (body_girth + 0.04) / (2 * kPi), 1e-3);

  t.kind = gf::GirthTarget::length;
  t.value_m = 1.2;
  targets.clear();
  for (const auto& c : gf::girth_constraints(g, body, t)) targets.push_back(c.target);
  EXPECT_NEAR(polygon_length(targets), 1.2, 1e-3);

  t.kind = gf::GirthTarget::none;
  EXPECT_TRUE(gf::girth_constraints(g, body, t).empty());
}

TEST(Girth, EditedControlPointsMoveTheTargets) {
  const TriMesh g = tube(0.16, 64, 10, 0, 1);
  const TriMesh body = tube(0.15, 64, 10, 0, 1);
  gf::GirthTarget t;
  t.plane = horizontal(0.37);
  const gf::GirthCurve c = gf::fit_girth_curve(gf::garment_section(g, t.plane), 12);
  t.kind = gf::GirthTarget::control_points;
  t.control = c.control;
  for (int i = 0; i < t.control.rows(); ++i) {   // loosen by 10 % in x, keep z
    t.control(i, 0) *= 1.1;
  }
  const auto cs = gf::girth_constraints(g, body, t);
  ASSERT_EQ(cs.size(), 128u);
  for (const auto& k : cs) {
    Vec3 p = Vec3::Zero();
    for (int i = 0; i < 3; ++i)
      if (k.vertex[i] >= 0) p += k.weight[i] * g.V.row(k.vertex[i]).transpose();
    EXPECT_NEAR(k.target.x(), 1.1 * p.x(), 2e-3);
    EXPECT_NEAR(k.target.z(), p.z(), 2e-3);
  }
  t.control.conservativeResize(3, 3);
  EXPECT_THROW(gf::girth_constraints(g, body, t), gf::Error);
}

TEST(Girth, EaseMeasuresEverythingTheGarmentWraps) {
  // A skirt around two legs: the tape goes around both thighs, not one.
  const double r = 0.08;
  const TriMesh legs = gf::test::concat(tube(r, 64, 5, 0, 1, -0.1), tube(r, 64, 5, 0, 1, 0.1));
  const TriMesh skirt = tube(0.25, 64, 5, 0, 1);
  const Plane plane = horizontal(0.6);
  const double both = 2 * kPi * r + 2 * 0.2;
  EXPECT_NEAR(gf::body_girth_m(legs, plane), 2 * kPi * r, 0.005 * 2 * kPi * r);
  EXPECT_NEAR(gf::body_girth_inside_m(legs, plane, gf::garment_section(skirt, plane)), both,
              0.005 * both);
  gf::GirthTarget t;
  t.plane = plane;
  t.kind = gf::GirthTarget::ease;
  t.value_m = 0.1;
  std::vector<Vec3> targets;
  for (const auto& c : gf::girth_constraints(skirt, legs, t)) targets.push_back(c.target);
  EXPECT_NEAR(polygon_length(targets), both + 0.1, 1e-3);
  EXPECT_NEAR(gf::girth_target_length_m(skirt, legs, t), both + 0.1, 0.005 * both);
}

TEST(Girth, TapeMeasureBridgesConcavities) {
  // A square loop with a deep notch: the hull is the square.
  std::vector<SectionPoint> sec;
  for (const Vec3& p : {Vec3(0, 0, 0), Vec3(1, 0, 0), Vec3(1, 0, 1), Vec3(0.5, 0, 0.2),
                        Vec3(0, 0, 1)})
    sec.push_back({0, 1, 0, p});
  const Plane plane{Vec3(0.5, 0, 0.5), Vec3(0, 1, 0)};
  EXPECT_NEAR(gf::convex_hull_length_m(sec, plane), 4.0, 1e-12);
  EXPECT_GT(gf::section_length_m(sec), 4.0);
}

}  // namespace
