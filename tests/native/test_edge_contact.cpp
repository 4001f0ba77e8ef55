// Contact by edges (edge_contact.h): body features that pass between the vertices of the cloth,
// which the vertex tests of §5.3 do not see. The cloth here is a ribbon (every face on its
// boundary, where the cover test does not pull), so only the edge contacts can move it.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "edge_contact.h"
#include "local_adjust.h"
#include "mesh_geometry.h"
#include "metrics.h"
#include "test_meshes.h"

namespace {

using gf::MatX3;
using gf::Vec3;

// A closed cylinder of radius r along X (x in [-half, half]) with its axis at height y, outward.
gf::TriMesh cylinder_along_x(double r, double y, double half, int rings, int segments) {
  gf::TriMesh m;
  const int n = (rings + 1) * segments;
  m.V.resize(n + 2, 3);
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = 2 * M_PI * j / segments;
      m.V.row(i * segments + j) << -half + 2 * half * i / rings, y + r * std::cos(th), r * std::sin(th);
    }
  m.V.row(n) << -half, y, 0;
  m.V.row(n + 1) << half, y, 0;
  m.F.resize(2 * rings * segments + 2 * segments, 3);
  int f = gf::test::tube_faces(m.F, rings, segments);
  for (int j = 0; j < segments; ++j) {
    const int a = j, b = (j + 1) % segments, top = rings * segments;
    m.F.row(f++) << n, b, a;
    m.F.row(f++) << n + 1, top + a, top + b;
  }
  return m;
}

// A flat ribbon at height 0 facing +Y: two rows of vertices at z = -w and z = +w, columns
// `step` apart along X, centred on x = 0.
gf::TriMesh ribbon(int columns, double step, double w) {
  gf::TriMesh m;
  m.V.resize(2 * columns, 3);
  for (int i = 0; i < columns; ++i) {
    const double x = (i - 0.5 * (columns - 1)) * step;
    m.V.row(i) << x, 0, w;
    m.V.row(columns + i) << x, 0, -w;
  }
  m.F.resize(2 * (columns - 1), 3);
  for (int i = 0; i + 1 < columns; ++i) {
    m.F.row(2 * i) << i, i + 1, columns + i + 1;
    m.F.row(2 * i + 1) << i, columns + i + 1, columns + i;
  }
  return m;
}

struct Body {
  gf::TriMesh mesh;
  gf::InsideTest inside;
  MatX3 normals;
  explicit Body(const gf::TriMesh& m) : mesh(m), inside(m), normals(gf::vertex_normals(m.V, m.F)) {}
};

MatX3 adjust(const gf::TriMesh& garment, const Body& body, gf::AdjustReport& report,
             const gf::AdjustOptions& options = {}) {
  gf::LocalAdjuster adjuster;
  adjuster.precompute(garment);
  return adjuster.adjust(garment.V, body.mesh, body.inside, body.normals, gf::VecX(), options, {}, &report);
}

double min_signed_distance(const MatX3& X, const Body& body) {
  double m = 1e30;
  for (int i = 0; i < X.rows(); ++i) m = std::min(m, body.inside.signed_distance(X.row(i)));
  return m;
}

// A finger (r 6 mm, its top 4 mm above the cloth) lying across a ribbon 2 cm wide: the
// ribbon's vertices are 4 mm off it, each edge across the ribbon cuts through it. With the edge
// constraints in the passes (AdjustOptions::edge_contact_passes).
TEST(EdgeContact, ThinCylinderBetweenTwoClothVerticesEndsUnderTheCloth) {
  const Body body(cylinder_along_x(0.006, -0.002, 0.1, 20, 16));
  const gf::TriMesh garment = ribbon(11, 0.01, 0.01);
  ASSERT_GT(min_signed_distance(garment.V, body), 0.004);
  const int before = gf::crossing_edges(garment.V, garment.F, body.inside.bvh());
  ASSERT_GE(before, 11);
  gf::AdjustOptions options;
  options.resolve_edge_contacts = true;
  options.edge_contact_passes = true;
  gf::AdjustReport report;
  const MatX3 X = adjust(garment, body, report, options);
  EXPECT_EQ(gf::crossing_edges(X, garment.F, body.inside.bvh()), 0);
  EXPECT_GE(report.edge_constraints, 11);
  EXPECT_EQ(report.edge_crossings_before_settle, 0);   // the passes did it, not the final step
  EXPECT_EQ(report.edge_crossings_left, 0);
  EXPECT_GE(min_signed_distance(X, body), 0.0);
  // Out over the top (4 mm), not parted around the sides: the middle of each edge across
  // the ribbon lies above the finger, by about the offset, and the ribbon keeps its faces.
  for (int i = 0; i < 11; ++i) {
    const Vec3 mid = 0.5 * (X.row(i) + X.row(11 + i)).transpose();
    if (std::abs(mid.x()) > 0.09) continue;
    EXPECT_GT(mid.y(), 0.004) << "column " << i;
    EXPECT_LT(mid.y(), 0.012) << "column " << i;
  }
  EXPECT_EQ(gf::flipped_faces(garment.F, garment.V, X), 0);
}

// Without the edge contacts the same ribbon stays through the finger: the vertex tests see
// nothing (its vertices are all outside, its faces all on its boundary).
TEST(EdgeContact, VertexTestsAloneLeaveTheFingerThrough) {
  const Body body(cylinder_along_x(0.006, -0.002, 0.1, 20, 16));
  const gf::TriMesh garment = ribbon(11, 0.01, 0.01);
  gf::AdjustOptions options;
  options.resolve_edge_contacts = false;
  gf::AdjustReport report;
  const MatX3 X = adjust(garment, body, report, options);
  EXPECT_GE(gf::crossing_edges(X, garment.F, body.inside.bvh()), 11);
  EXPECT_EQ(report.edge_constraints, 0);
}

// The final step alone (no edge constraints in the passes) gets the ribbon out over the finger
// too, moving its vertices directly, without turning a face over.
TEST(EdgeContact, FinalStepAloneTakesTheClothOutOverTheFinger) {
  const Body body(cylinder_along_x(0.006, -0.002, 0.1, 20, 16));
  const gf::TriMesh garment = ribbon(11, 0.01, 0.01);
  gf::AdjustOptions options;
  options.resolve_edge_contacts = true;
  options.edge_contact_passes = false;
  gf::AdjustReport report;
  const MatX3 X = adjust(garment, body, report, options);
  EXPECT_EQ(report.edge_constraints, 0);
  EXPECT_GE(report.edge_crossings_before_settle, 11);
  EXPECT_GT(report.edge_vertices_settled, 0);
  EXPECT_EQ(report.edge_crossings_left, 0);
  EXPECT_EQ(gf::crossing_edges(X, garment.F, body.inside.bvh()), 0);
  EXPECT_GE(min_signed_distance(X, body), 0.0);
  EXPECT_EQ(gf::flipped_faces(garment.F, garment.V, X), 0);
}

// A spike (a nipple) through the middle of a coarse face: no edge of the cloth touches it, the
// body's edges cross the cloth; the face goes out over its tip.
TEST(EdgeContact, SpikeThroughAFaceGoesUnderIt) {
  gf::TriMesh spike;
  spike.V.resize(5, 3);
  // A square pyramid around (x, z) = (0.025, 0.012) (inside the ribbon's third face), its tip
  // 4 mm above the cloth, its base 2 cm below.
  const double cx = 0.025, cz = 0.012, h = 0.004;
  spike.V << cx - 0.004, -0.02, cz - 0.004, cx + 0.004, -0.02, cz - 0.004, cx + 0.004, -0.02, cz + 0.004,
      cx - 0.004, -0.02, cz + 0.004, cx, h, cz;
  spike.F.resize(6, 3);
  spike.F << 0, 1, 2, 0, 2, 3, 0, 4, 1, 1, 4, 2, 2, 4, 3, 3, 4, 0;
  const Body body(spike);
  const gf::TriMesh garment = ribbon(3, 0.04, 0.02);   // faces 4 cm by 4 cm
  ASSERT_GT(min_signed_distance(garment.V, body), 0.004);
  ASSERT_EQ(gf::crossing_edges(garment.V, garment.F, body.inside.bvh()), 0);
  const gf::TriangleBvh before(garment);
  ASSERT_GT(gf::crossing_edges(spike.V, spike.F, before), 0);
  gf::AdjustOptions options;
  options.resolve_edge_contacts = true;
  options.edge_contact_passes = true;
  gf::AdjustReport report;
  const MatX3 X = adjust(garment, body, report, options);
  const gf::TriangleBvh after(gf::TriMesh{X, garment.F});
  EXPECT_EQ(gf::crossing_edges(spike.V, spike.F, after), 0);
  EXPECT_EQ(gf::crossing_edges(X, garment.F, body.inside.bvh()), 0);
  EXPECT_GT(report.edge_constraints, 0);
  EXPECT_EQ(report.edge_crossings_left, 0);
  EXPECT_EQ(gf::flipped_faces(garment.F, garment.V, X), 0);
}

// The clearance that lets a pass skip an edge (edge_contact.h) is the distance between the
// segment and the triangle: never more (an edge skipped could then cross), and here, where the
// sampled distance is below the cap, no less than it by more than the sampling step.
TEST(EdgeContact, SegmentTriangleClearanceIsTheirDistance) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  // Above the triangle, parallel to it; beside it, above its plane; through it; in its plane
  // (taken as touching); the cap.
  EXPECT_NEAR(gf::segment_triangle_clearance(Vec3(0.1, 0.1, 0.2), Vec3(0.3, 0.2, 0.2), a, b, c, 1.0), 0.2, 1e-9);
  EXPECT_NEAR(gf::segment_triangle_clearance(Vec3(-0.5, -1, 0.1), Vec3(-0.5, 2, 0.1), a, b, c, 1.0), std::sqrt(0.26), 1e-9);
  EXPECT_EQ(gf::segment_triangle_clearance(Vec3(0.2, 0.2, -1), Vec3(0.2, 0.2, 1), a, b, c, 1.0), 0.0);
  EXPECT_EQ(gf::segment_triangle_clearance(Vec3(-1, 0.2, 0), Vec3(2, 0.2, 0), a, b, c, 1.0), 0.0);
  EXPECT_EQ(gf::segment_triangle_clearance(Vec3(0.1, 0.1, 0.5), Vec3(0.3, 0.2, 0.6), a, b, c, 0.01), 0.01);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1, 1);
  auto point = [&] { return Vec3(u(rng), u(rng), 0.3 * u(rng)); };
  int near = 0;
  for (int k = 0; k < 2000; ++k) {
    const Vec3 p = point(), q = point(), ta = point(), tb = point(), tc = point();
    const double cap = 0.5, bound = gf::segment_triangle_clearance(p, q, ta, tb, tc, cap);
    double sampled = 1e30;
    constexpr int kSamples = 400;
    for (int i = 0; i <= kSamples; ++i) {
      Vec3 at, bary;
      const Vec3 x = p + (q - p) * (double(i) / kSamples);
      sampled = std::min(sampled, std::sqrt(gf::closest_point_on_triangle(x, ta, tb, tc, at, bary)));
    }
    ASSERT_GE(bound, 0.0);
    ASSERT_LE(bound, cap);
    ASSERT_LE(bound, sampled + 1e-12) << "case " << k;
    if (sampled < cap - 0.01) {
      EXPECT_GE(bound, sampled - (q - p).norm() / kSamples - 1e-9) << "case " << k;
      ++near;
    }
  }
  EXPECT_GT(near, 500);
}

// An edit (here a constraint added, as a girth target is) starts from the last call's state,
// the clearances of its edge tests included, and ends near where a fresh adjuster ends: within
// 0.1 mm without edge contact; with it, the edge constraints the first call made stay in the
// edit (as penetration constraints do) and hold the cloth over the finger a little differently.
TEST(EdgeContact, AnEditWithEdgeContactEndsNearAFitFromScratch) {
  const Body body(cylinder_along_x(0.006, -0.002, 0.1, 20, 16));
  const gf::TriMesh garment = ribbon(11, 0.01, 0.01);
  // The middle column's near vertex pulled 5 mm up.
  const std::vector<gf::SurfaceConstraint> lift{
      {Eigen::Vector3i(5, -1, -1), Vec3(1, 0, 0), Vec3(garment.V.row(5)) + Vec3(0, 0.005, 0), 1.0}};
  for (const bool edges : {false, true}) {
    gf::AdjustOptions options;
    options.resolve_edge_contacts = edges;
    gf::LocalAdjuster edited;
    edited.precompute(garment);
    gf::AdjustReport first, warm, cold;
    edited.adjust(garment.V, body.mesh, body.inside, body.normals, gf::VecX(), options, {}, &first);
    const MatX3 X = edited.adjust(garment.V, body.mesh, body.inside, body.normals, gf::VecX(), options, lift, &warm);
    gf::LocalAdjuster fresh;
    fresh.precompute(garment);
    const MatX3 Y = fresh.adjust(garment.V, body.mesh, body.inside, body.normals, gf::VecX(), options, lift, &cold);
    EXPECT_TRUE(warm.warm_start);
    EXPECT_FALSE(cold.warm_start);
    EXPECT_GT((X.row(5) - garment.V.row(5)).y(), 0.004);
    const double apart = (X - Y).rowwise().norm().maxCoeff();
    if (!edges) {
      EXPECT_LT(apart, 1e-4);
      continue;
    }
    EXPECT_GT(first.edge_constraints, 0);
    EXPECT_EQ(gf::crossing_edges(X, garment.F, body.inside.bvh()), 0);
    EXPECT_EQ(gf::crossing_edges(Y, garment.F, body.inside.bvh()), 0);
    EXPECT_LT(apart, 0.003);
  }
}

}  // namespace
