// Local adjustment (paper §5.1-5.3) on procedural garments: penetrations resolved in both
// directions, detail (ruffles) kept, loose parts left alone, loading regions pulled on.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "local_adjust.h"
#include "test_meshes.h"

namespace {

using gf::MatX3;
using gf::Vec3;

// Open tube around the Y axis, y in [y0, y1], radius r(theta, y); outward-facing.
template <class Radius>
gf::TriMesh tube(double y0, double y1, int rings, int segments, Radius radius) {
  gf::TriMesh m;
  m.V.resize((rings + 1) * segments, 3);
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double y = y0 + (y1 - y0) * i / rings, th = 2 * M_PI * j / segments;
      const double r = radius(th, y);
      m.V.row(i * segments + j) << r * std::cos(th), y, -r * std::sin(th);
    }
  m.F.resize(2 * rings * segments, 3);
  gf::test::tube_faces(m.F, rings, segments);
  return m;
}

// Closed cylinder body (tube plus fan caps), radius r, y in [y0, y1].
gf::TriMesh cylinder_body(double r, double y0, double y1, int rings, int segments) {
  gf::TriMesh t = tube(y0, y1, rings, segments, [r](double, double) { return r; });
  const int n = int(t.V.rows());
  gf::TriMesh m;
  m.V.resize(n + 2, 3);
  m.V.topRows(n) = t.V;
  m.V.row(n) << 0, y0, 0;
  m.V.row(n + 1) << 0, y1, 0;
  m.F.resize(t.F.rows() + 2 * segments, 3);
  m.F.topRows(t.F.rows()) = t.F;
  int f = int(t.F.rows());
  const int top = rings * segments;
  for (int j = 0; j < segments; ++j) {
    const int a = j, b = (j + 1) % segments;
    m.F.row(f++) << n, b, a;
    m.F.row(f++) << n + 1, top + a, top + b;
  }
  return m;
}

// A torso (r 12 cm) with an arm (r 4 cm) hanging beside it, overlapping it by 2 cm, as posed
// bodies do at the armpit.
gf::TriMesh torso_and_arm() {
  gf::TriMesh arm = cylinder_body(0.04, 0.0, 1.0, 40, 24);
  for (int i = 0; i < arm.V.rows(); ++i) arm.V(i, 0) += 0.14;
  return gf::test::concat(cylinder_body(0.12, 0.0, 1.0, 40, 48), arm);
}

// A wavy tube around that torso, cutting into the arm.
gf::TriMesh wavy_tube() {
  return tube(0.3, 0.7, 16, 40, [](double th, double y) {
    return 0.125 + 0.004 * std::sin(5 * th) * std::sin(9 * y);
  });
}

struct Body {
  gf::TriMesh mesh;
  gf::InsideTest inside;
  MatX3 normals;
  explicit Body(const gf::TriMesh& m)
      : mesh(m), inside(m), normals(gf::vertex_normals(m.V, m.F)) {}
};

MatX3 run(const gf::TriMesh& garment, const Body& body, const gf::VecX& t,
          gf::AdjustReport* report, const std::vector<gf::SurfaceConstraint>& extra = {},
          const gf::AdjustOptions& options = {}) {
  gf::LocalAdjuster adjuster;
  adjuster.precompute(garment);
  return adjuster.adjust(garment.V, body.mesh, body.inside, body.normals, t, options, extra, report);
}

double min_signed_distance(const MatX3& X, const Body& body) {
  double m = 1e30;
  for (int i = 0; i < X.rows(); ++i) m = std::min(m, body.inside.signed_distance(X.row(i)));
  return m;
}

int flipped_faces(const gf::TriMesh& before, const MatX3& after) {
  int n = 0;
  for (int f = 0; f < before.F.rows(); ++f) {
    auto normal = [&](const MatX3& V) {
      const Vec3 a = V.row(before.F(f, 0)), b = V.row(before.F(f, 1)), c = V.row(before.F(f, 2));
      return Vec3((b - a).cross(c - a));
    };
    if (normal(before.V).dot(normal(after)) <= 0) ++n;
  }
  return n;
}

TEST(LocalAdjust, TubeInsideACylinderEndsOutsideIt) {
  const Body body(cylinder_body(0.15, 0.0, 1.0, 40, 48));
  const gf::TriMesh garment = tube(0.2, 0.8, 24, 36, [](double, double) { return 0.13; });
  ASSERT_LT(min_signed_distance(garment.V, body), -0.019);
  gf::AdjustReport report;
  const MatX3 X = run(garment, body, gf::VecX(), &report);
  EXPECT_TRUE(report.converged);
  EXPECT_EQ(report.garment_inside_start, garment.V.rows());
  EXPECT_EQ(report.garment_inside, 0);
  EXPECT_GE(min_signed_distance(X, body), 0.0);
  EXPECT_LE(report.iterations, gf::AdjustOptions{}.max_iterations);
  EXPECT_EQ(flipped_faces(garment, X), 0);
  // Pushed out evenly to about the offset outside the body, not beyond.
  for (int i = 0; i < X.rows(); ++i) {
    const double r = std::hypot(X(i, 0), X(i, 2));
    EXPECT_GT(r, 0.15);
    EXPECT_LT(r, 0.16);
  }
}

// An arm hanging against the torso: two parallel cylinders that overlap by 2 cm (posed bodies
// do this at the armpit). A tube around the torso, cutting into both, has to end outside the
// union: inside the overlap the normals of the two buried sheets point back into the body.
TEST(LocalAdjust, GarmentLeavesTheOverlapOfAnArmAndTheTorso) {
  const Body body(torso_and_arm());
  const gf::TriMesh garment = tube(0.3, 0.7, 16, 40, [](double, double) { return 0.115; });
  ASSERT_LT(min_signed_distance(garment.V, body), -0.004);
  gf::AdjustReport report;
  const MatX3 X = run(garment, body, gf::VecX(), &report);
  EXPECT_EQ(report.garment_inside, 0);
  EXPECT_GE(min_signed_distance(X, body), -0.001);
}

// A body with a bump the garment was not cut for (a large bust under a shirt made for a small
// one): a torso with a half ball 7 cm high in front, a tube 1 cm off the torso. The closest
// way out of most of the tube's front is up, down or sideways off the bulge, which would part
// the cloth around it; the cloth has to stretch over it instead.
TEST(LocalAdjust, GarmentStretchesOverABumpInsteadOfPartingAroundIt) {
  const double front = 1.5 * M_PI;   // tube() puts theta = 3 pi / 2 at +z
  gf::TriMesh torso = cylinder_body(0.12, 0.0, 1.0, 60, 72);
  for (int i = 0; i < torso.V.rows(); ++i) {
    const Vec3 p = torso.V.row(i);
    const double r = std::hypot(p.x(), p.z());
    if (r < 0.1) continue;   // the caps' centres
    double th = std::atan2(-p.z(), p.x());
    if (th < 0) th += 2 * M_PI;
    const double s = 0.12 * (th - front), dy = p.y() - 0.5;
    const double bulge = std::sqrt(std::max(0.0, 0.07 * 0.07 - s * s - dy * dy));
    torso.V(i, 0) *= (r + bulge) / r;
    torso.V(i, 2) *= (r + bulge) / r;
  }
  const Body body(torso);
  const gf::TriMesh garment = tube(0.3, 0.7, 30, 56, [](double, double) { return 0.13; });
  ASSERT_LT(min_signed_distance(garment.V, body), -0.02);
  gf::AdjustReport report;
  const MatX3 X = run(garment, body, gf::VecX(), &report);
  EXPECT_EQ(report.garment_inside, 0);
  // Every vertex of the bulge's front has cloth in front of it.
  const gf::TriangleBvh cloth(gf::TriMesh{X, garment.F});
  int bare = 0, bulge = 0;
  for (int b = 0; b < body.mesh.V.rows(); ++b) {
    const Vec3 q = body.mesh.V.row(b);
    if (q.z() < 0.14) continue;
    ++bulge;
    bare += cloth.raycast(q, Vec3(0, 0, 1), 0.1).triangle < 0;
  }
  EXPECT_GT(bulge, 20);
  EXPECT_EQ(bare, 0);
  EXPECT_EQ(flipped_faces(garment, X), 0);
}

TEST(LocalAdjust, RuffleKeepsItsAmplitude) {
  // A flounce whose troughs cut 1.2 cm into the body: pushed out, it keeps its folds.
  const Body body(cylinder_body(0.15, 0.0, 1.0, 40, 64));
  const double amplitude = 0.01;
  const int segments = 96;
  auto radius = [&](double th, double) { return 0.148 + amplitude * std::sin(8 * th); };
  const gf::TriMesh garment = tube(0.3, 0.7, 16, segments, radius);
  gf::AdjustReport report;
  const MatX3 X = run(garment, body, gf::VecX(), &report);
  EXPECT_TRUE(report.converged);
  EXPECT_GE(min_signed_distance(X, body), 0.0);
  // Amplitude per ring: half the spread of the radius around its mean.
  double mean_amplitude = 0;
  const int rings = int(garment.V.rows()) / segments;
  for (int i = 0; i < rings; ++i) {
    double lo = 1e9, hi = -1e9;
    for (int j = 0; j < segments; ++j) {
      const int v = i * segments + j;
      const double r = std::hypot(X(v, 0), X(v, 2));
      lo = std::min(lo, r);
      hi = std::max(hi, r);
    }
    mean_amplitude += 0.5 * (hi - lo) / rings;
  }
  EXPECT_NEAR(mean_amplitude, amplitude, 0.1 * amplitude);
  EXPECT_EQ(flipped_faces(garment, X), 0);
}

TEST(LocalAdjust, CoarseGarmentCoversTheBodyVerticesPokingThrough) {
  // A coarse closed polyhedron whose vertices lie 4 mm off a fine sphere: its flat faces cut
  // into the sphere, and the sphere's vertices between the garment's poke through.
  const Body body(gf::test::uv_sphere(0.1, 40, 60));
  const gf::TriMesh garment = gf::test::uv_sphere(0.104, 8, 10);
  auto poking = [&](const MatX3& X) {
    // Garment is convex: a body vertex is outside it when outside any face plane.
    int count = 0;
    for (int b = 0; b < body.mesh.V.rows(); ++b) {
      const Vec3 q = body.mesh.V.row(b);
      for (int f = 0; f < garment.F.rows(); ++f) {
        const Vec3 a = X.row(garment.F(f, 0)), b1 = X.row(garment.F(f, 1)), c = X.row(garment.F(f, 2));
        const Vec3 n = (b1 - a).cross(c - a).normalized();
        if ((q - a).dot(n) > 1e-4) {
          ++count;
          break;
        }
      }
    }
    return count;
  };
  ASSERT_GT(poking(garment.V), 100);
  gf::AdjustReport report;
  const MatX3 X = run(garment, body, gf::VecX(), &report);
  EXPECT_GT(report.body_outside_start, 100);
  EXPECT_EQ(report.body_outside, 0);
  EXPECT_GT(report.cover_constraints, 0);
  EXPECT_EQ(poking(X), 0);
  EXPECT_GE(min_signed_distance(X, body), 0.0);
  EXPECT_EQ(flipped_faces(garment, X), 0);
}

TEST(LocalAdjust, PassesOnTheFactorsTheyHaveGiveTheSameFit) {
  // After the first passes, each pass changes a few constraints and solves with the factors
  // it has. Four passes, before the symmetric case's ties (equidistant closest points) make the
  // two runs pick differently.
  const Body body(torso_and_arm());
  const gf::TriMesh garment = wavy_tube();
  gf::AdjustOptions updating, factorizing;
  updating.max_iterations = factorizing.max_iterations = 4;
  factorizing.max_new_update_terms = 0;
  gf::AdjustReport updated, factorized;
  const MatX3 X = run(garment, body, gf::VecX(), &updated, {}, updating);
  const MatX3 Y = run(garment, body, gf::VecX(), &factorized, {}, factorizing);
  EXPECT_EQ(updated.iterations, 4);
  EXPECT_EQ(factorized.iterations, 4);
  EXPECT_EQ(factorized.factorizations, 4);
  EXPECT_LT(updated.factorizations, 4);
  EXPECT_GT(updated.penetration_constraints + updated.cover_constraints, 100);
  EXPECT_LT((X - Y).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(LocalAdjust, PassesPastTheFoldFreeCountNeitherFoldNorLoseGround) {
  // After fold_free_after passes, more go on only while they flip no more faces, and the result
  // is never worse than at that pass.
  const Body body(torso_and_arm());
  const gf::TriMesh garment = wavy_tube();
  gf::AdjustOptions two, more;
  two.max_iterations = 2;
  more.max_iterations = 8;
  more.fold_free_after = 2;
  gf::AdjustReport at_two, after;
  const MatX3 X2 = run(garment, body, gf::VecX(), &at_two, {}, two);
  const MatX3 X = run(garment, body, gf::VecX(), &after, {}, more);
  EXPECT_FALSE(at_two.converged);
  EXPECT_GT(after.iterations, 2);
  EXPECT_LE(flipped_faces(garment, X), flipped_faces(garment, X2));
  EXPECT_LE(after.garment_inside + after.body_outside, at_two.garment_inside + at_two.body_outside);
}

TEST(LocalAdjust, LooseGarmentKeepsItsEase) {
  // 5 cm of ease everywhere, and the whole body a loading region: nothing pulls it in.
  const Body body(cylinder_body(0.15, 0.0, 1.0, 40, 48));
  const gf::TriMesh garment = tube(0.2, 0.8, 24, 36, [](double, double) { return 0.20; });
  gf::AdjustReport report;
  const MatX3 X = run(garment, body, gf::VecX::Ones(body.mesh.V.rows()), &report);
  EXPECT_TRUE(report.converged);
  EXPECT_EQ(report.loading_constraints, 0);
  EXPECT_LT((X - garment.V).rowwise().norm().maxCoeff(), 1e-6);
}

TEST(LocalAdjust, LoadingRegionPullsAGarmentIntoContact) {
  // 6 mm off the body; loading region on the upper half: that half comes to the offset, the
  // lower half (no region) keeps most of its gap.
  const Body body(cylinder_body(0.15, 0.0, 1.0, 40, 48));
  const gf::TriMesh garment = tube(0.2, 0.8, 24, 36, [](double, double) { return 0.156; });
  gf::VecX t = gf::VecX::Zero(body.mesh.V.rows());
  for (int i = 0; i < body.mesh.V.rows(); ++i)
    if (body.mesh.V(i, 1) > 0.5) t[i] = 1.0;
  gf::AdjustReport report;
  const MatX3 X = run(garment, body, t, &report);
  EXPECT_GT(report.loading_constraints, 0);
  double gap_top = 0, gap_bottom = 0;
  int n_top = 0, n_bottom = 0;
  for (int i = 0; i < X.rows(); ++i) {
    const double gap = std::hypot(X(i, 0), X(i, 2)) - 0.15;
    if (garment.V(i, 1) > 0.65) gap_top += gap, ++n_top;
    if (garment.V(i, 1) < 0.35) gap_bottom += gap, ++n_bottom;
  }
  gap_top /= n_top;
  gap_bottom /= n_bottom;
  EXPECT_LT(gap_top, 0.0035);
  EXPECT_GT(gap_bottom, 0.0045);
  EXPECT_GE(min_signed_distance(X, body), 0.0);
}

TEST(LocalAdjust, RegionEditStartsWarmAndMatchesAColdSolve) {
  // A tube 1 cm inside the body (penetrations to resolve) with a loading region that grows:
  // the second call reuses the first's state and lands where a fresh adjuster does.
  const Body body(cylinder_body(0.15, 0.0, 1.0, 40, 48));
  const gf::TriMesh garment = tube(0.2, 0.8, 24, 36, [](double th, double y) {
    return 0.14 + 0.03 * (y > 0.5) + 0.002 * std::cos(5 * th);
  });
  gf::VecX t1 = gf::VecX::Zero(body.mesh.V.rows()), t2 = t1;
  for (int i = 0; i < body.mesh.V.rows(); ++i) {
    if (body.mesh.V(i, 1) > 0.7) t1[i] = 1.0;
    if (body.mesh.V(i, 1) > 0.55) t2[i] = 1.0;
  }
  gf::LocalAdjuster adjuster;
  adjuster.precompute(garment);
  gf::AdjustReport first, edited, cold;
  adjuster.adjust(garment.V, body.mesh, body.inside, body.normals, t1, gf::AdjustOptions{}, {}, &first);
  const MatX3 warm = adjuster.adjust(garment.V, body.mesh, body.inside, body.normals, t2,
                                     gf::AdjustOptions{}, {}, &edited);
  const MatX3 fresh = run(garment, body, t2, &cold);
  EXPECT_FALSE(first.warm_start);
  EXPECT_TRUE(edited.warm_start);
  EXPECT_FALSE(cold.warm_start);
  EXPECT_TRUE(edited.converged);
  EXPECT_LE(edited.iterations, cold.iterations);
  EXPECT_GE(min_signed_distance(warm, body), 0.0);
  EXPECT_LT((warm - fresh).rowwise().norm().maxCoeff(), 0.002);
  // Another start (the garment moved) is a cold start again.
  MatX3 moved = garment.V;
  moved.col(1).array() += 0.01;
  gf::AdjustReport other;
  adjuster.adjust(moved, body.mesh, body.inside, body.normals, t2, gf::AdjustOptions{}, {}, &other);
  EXPECT_FALSE(other.warm_start);
}

TEST(LocalAdjust, ExtraConstraintsAreHonouredAndChecked) {
  const Body body(cylinder_body(0.15, 0.0, 1.0, 20, 24));
  const gf::TriMesh garment = tube(0.2, 0.8, 12, 18, [](double, double) { return 0.20; });
  // Pull the midpoint of an edge of G outwards by 2 cm (a girth target, §5.4).
  const int a = 6 * 18, b = 6 * 18 + 1;
  const Vec3 mid = 0.5 * (garment.V.row(a) + garment.V.row(b)).transpose();
  const Vec3 out = Vec3(mid.x(), 0, mid.z()).normalized();
  gf::SurfaceConstraint c{Eigen::Vector3i(a, b, -1), Vec3(0.5, 0.5, 0), mid + 0.02 * out, 5.0};
  gf::AdjustReport report;
  const MatX3 X = run(garment, body, gf::VecX(), &report, {c});
  const Vec3 moved = 0.5 * (X.row(a) + X.row(b)).transpose();
  EXPECT_LT((moved - c.target).norm(), 0.004);
  // Vertices that share no face cannot carry one constraint.
  gf::SurfaceConstraint bad{Eigen::Vector3i(0, 5 * 18 + 9, -1), Vec3(0.5, 0.5, 0), mid, 1.0};
  EXPECT_THROW(run(garment, body, gf::VecX(), &report, {bad}), gf::Error);
}

TEST(LocalAdjust, RejectsBadInput) {
  const Body body(cylinder_body(0.15, 0.0, 1.0, 10, 12));
  const gf::TriMesh garment = tube(0.2, 0.8, 6, 12, [](double, double) { return 0.2; });
  gf::LocalAdjuster adjuster;
  gf::AdjustReport report;
  try {
    adjuster.adjust(garment.V, body.mesh, body.inside, body.normals, gf::VecX(), {}, {}, &report);
    FAIL() << "adjust before precompute";
  } catch (const gf::Error& e) {
    EXPECT_EQ(e.status, gf::Status::not_ready);
  }
  adjuster.precompute(garment);
  EXPECT_THROW(adjuster.adjust(garment.V.topRows(5), body.mesh, body.inside, body.normals,
                               gf::VecX(), {}, {}, &report),
               gf::Error);
  MatX3 nan = garment.V;
  nan(3, 1) = std::nan("");
  EXPECT_THROW(adjuster.adjust(nan, body.mesh, body.inside, body.normals, gf::VecX(), {}, {}, &report),
               gf::Error);
  EXPECT_THROW(adjuster.adjust(garment.V, body.mesh, body.inside, body.normals, gf::VecX::Ones(3),
                               {}, {}, &report),
               gf::Error);
  gf::TriMesh broken = garment;
  broken.F(0, 0) = 10000;
  EXPECT_THROW(adjuster.precompute(broken), gf::Error);
}

}  // namespace
