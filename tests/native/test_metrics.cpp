// measure_fit() on tiny constructed fits whose metrics are known.
#include <gtest/gtest.h>

#include <cmath>

#include "metrics.h"
#include "test_meshes.h"

namespace {

using gf::Vec3;


// The band of a sphere between two latitudes (an open tube, like a skirt), faces kept as they
// are, unused vertices kept too.
gf::TriMesh band(const gf::TriMesh& s, double y_min, double y_max) {
  std::vector<int> keep;
  for (int f = 0; f < s.F.rows(); ++f) {
    const double y = (s.V(s.F(f, 0), 1) + s.V(s.F(f, 1), 1) + s.V(s.F(f, 2), 1)) / 3;
    if (y > y_min && y < y_max) keep.push_back(f);
  }
  gf::TriMesh b;
  b.V = s.V;
  b.F.resize(int(keep.size()), 3);
  for (size_t i = 0; i < keep.size(); ++i) b.F.row(int(i)) = s.F.row(keep[i]);
  return b;
}

gf::TriMesh reversed(gf::TriMesh m) {
  m.F.col(1).swap(m.F.col(2));
  return m;
}

// A closed ring of tube radius r around the y axis at distance R (no boundary at all, like the
// rolled rim of a cuff).
gf::TriMesh torus(double R, double r, int around, int tube) {
  gf::TriMesh t;
  t.V.resize(around * tube, 3);
  t.F.resize(2 * around * tube, 3);
  for (int i = 0; i < around; ++i)
    for (int j = 0; j < tube; ++j) {
      const double u = 2 * M_PI * i / around, w = 2 * M_PI * j / tube;
      t.V.row(i * tube + j) = Vec3((R + r * std::cos(w)) * std::cos(u), r * std::sin(w),
                                   (R + r * std::cos(w)) * std::sin(u)).transpose();
      const int a = i * tube + j, b = ((i + 1) % around) * tube + j;
      const int c = ((i + 1) % around) * tube + (j + 1) % tube, d = i * tube + (j + 1) % tube;
      t.F.row(2 * a) = Eigen::Vector3i(a, b, c).transpose();
      t.F.row(2 * a + 1) = Eigen::Vector3i(a, c, d).transpose();
    }
  return t;
}

struct Body {
  gf::TriMesh mesh = gf::test::uv_sphere(1.0, 48, 64);
  gf::InsideTest inside{mesh};
};

const Body& body() {
  static const Body b;
  return b;
}

TEST(MeasureFit, ShellInsideTheBody) {
  const gf::TriMesh g = gf::test::uv_sphere(0.97, 24, 32);
  const gf::FitMetrics m = gf::measure_fit(g, g.V, body().mesh, body().inside, gf::VecX());
  EXPECT_DOUBLE_EQ(m.garment_inside_body, 1.0);
  // Every body vertex is within 5 cm of the closed shell (no boundary) and 3 cm outside it.
  EXPECT_EQ(m.body_covered_vertices, int(body().mesh.V.rows()));
  EXPECT_DOUBLE_EQ(m.body_outside_garment, 1.0);
  EXPECT_DOUBLE_EQ(m.body_poking_through, 1.0);   // the shell runs 3 cm under the skin
  EXPECT_NEAR(m.gap_median_mm, 30, 2);
  EXPECT_EQ(m.flipped_faces, 0);
  EXPECT_DOUBLE_EQ(m.edge_strain_mean, 0);
}

TEST(MeasureFit, ShellOutsideTheBodyEitherOrientation) {
  for (const gf::TriMesh& g : {gf::test::uv_sphere(1.02, 24, 32), reversed(gf::test::uv_sphere(1.02, 24, 32))}) {
    const gf::FitMetrics m = gf::measure_fit(g, g.V, body().mesh, body().inside, gf::VecX());
    EXPECT_DOUBLE_EQ(m.garment_inside_body, 0.0);
    EXPECT_EQ(m.body_covered_vertices, int(body().mesh.V.rows()));
    // The garment's own winding number orients its normals outwards whatever its face order.
    EXPECT_DOUBLE_EQ(m.body_outside_garment, 0.0);
    EXPECT_NEAR(m.gap_median_mm, 20, 2);
  }
  // Inside-out fit of a reversed shell that sits inside the body: still all poke-through.
  const gf::TriMesh g = reversed(gf::test::uv_sphere(0.97, 24, 32));
  EXPECT_DOUBLE_EQ(gf::measure_fit(g, g.V, body().mesh, body().inside, gf::VecX()).body_outside_garment, 1.0);
}

TEST(MeasureFit, OpenBandExcludesBoundaryAndOrientsOutwards) {
  for (const gf::TriMesh& g : {band(gf::test::uv_sphere(0.98, 24, 32), -0.6, 0.6),
                               reversed(band(gf::test::uv_sphere(0.98, 24, 32), -0.6, 0.6))}) {
    const gf::FitMetrics m = gf::measure_fit(g, g.V, body().mesh, body().inside, gf::VecX());
    // Every triangle of the band's rim strip (latitudes 30-37.5 degrees) touches its boundary,
    // so the body vertices over it are not covered. Those of latitude 30 sit on a vertex of the
    // band (the body's rows are twice as fine), which a triangle off the boundary holds too:
    // covered, whichever triangle a closest-point search returns.
    int within = 0;
    for (int v = 0; v < body().mesh.V.rows(); ++v) within += std::abs(body().mesh.V(v, 1)) < 0.55;
    EXPECT_EQ(m.body_covered_vertices, within);
    EXPECT_DOUBLE_EQ(m.body_outside_garment, 1.0);   // the band is 2 cm inside the body
  }
  const gf::TriMesh loose = band(gf::test::uv_sphere(1.03, 24, 32), -0.6, 0.6);
  const gf::FitMetrics m = gf::measure_fit(loose, loose.V, body().mesh, body().inside, gf::VecX());
  EXPECT_GT(m.body_covered_vertices, 0);
  EXPECT_DOUBLE_EQ(m.body_outside_garment, 0.0);
}

TEST(MeasureFit, BodyBeyondAClosedRimIsOutsideButDoesNotPokeThrough) {
  // A ring around the equator, just off the body: the body vertices near it are covered (the
  // ring has no boundary) and outside it, yet no cloth runs under their skin.
  const gf::TriMesh ring = torus(1.03, 0.02, 96, 12);
  const gf::FitMetrics m = gf::measure_fit(ring, ring.V, body().mesh, body().inside, gf::VecX());
  EXPECT_GT(m.body_covered_vertices, 0);
  EXPECT_DOUBLE_EQ(m.body_outside_garment, 1.0);
  EXPECT_DOUBLE_EQ(m.body_poking_through, 0.0);
}

TEST(MeasureFit, ScaledRestGivesUniformStrain) {
  gf::TriMesh rest = gf::test::uv_sphere(1.05, 12, 16);
  const gf::MatX3 fitted = rest.V;
  rest.V /= 1.1;   // fitted is the rest garment scaled by 1.1
  const gf::FitMetrics m = gf::measure_fit(rest, fitted, body().mesh, body().inside, gf::VecX());
  EXPECT_NEAR(m.edge_strain_mean, 0.1, 1e-12);
  EXPECT_NEAR(m.edge_strain_p95, 0.1, 1e-12);
  EXPECT_EQ(m.flipped_faces, 0);
}

TEST(MeasureFit, StrainPercentileInterpolatesLikeNumpy) {
  gf::TriMesh rest;
  rest.V.resize(3, 3);
  rest.V << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  rest.F.resize(1, 3);
  rest.F << 0, 1, 2;
  gf::MatX3 fitted = rest.V;
  fitted(1, 0) = 2;   // strains 1, 0 and sqrt(5/2) - 1
  const gf::FitMetrics m = gf::measure_fit(rest, fitted, body().mesh, body().inside, gf::VecX());
  const double s = std::sqrt(2.5) - 1;
  EXPECT_NEAR(m.edge_strain_mean, (1 + s) / 3, 1e-12);
  EXPECT_NEAR(m.edge_strain_p95, s + 0.9 * (1 - s), 1e-12);   // numpy.percentile(.., 95)
}

TEST(MeasureFit, FlippedTriangleCountsOnce) {
  gf::TriMesh rest = gf::test::uv_sphere(1.05, 12, 16);
  // A separate triangle, then mirrored across its first edge in the fit.
  const int n = int(rest.V.rows());
  rest.V.conservativeResize(n + 3, 3);
  rest.V.row(n) = Vec3(0, 0, 2);
  rest.V.row(n + 1) = Vec3(0.1, 0, 2);
  rest.V.row(n + 2) = Vec3(0, 0.1, 2);
  rest.F.conservativeResize(rest.F.rows() + 1, 3);
  rest.F.row(rest.F.rows() - 1) = Eigen::Vector3i(n, n + 1, n + 2).transpose();
  gf::MatX3 fitted = rest.V;
  fitted.row(n + 2) = Vec3(0, -0.1, 2);
  const gf::FitMetrics m = gf::measure_fit(rest, fitted, body().mesh, body().inside, gf::VecX());
  EXPECT_EQ(m.flipped_faces, 1);
  EXPECT_DOUBLE_EQ(m.edge_strain_mean, 0);
}

TEST(MeasureFit, LoadingRegionContact) {
  const gf::TriMesh g = gf::test::uv_sphere(1.01, 24, 32);
  gf::VecX t = gf::VecX::Zero(body().mesh.V.rows());
  for (int v = 0; v < t.size(); ++v)
    if (body().mesh.V(v, 1) > 0.5) t[v] = 0.5;
  const gf::FitMetrics m = gf::measure_fit(g, g.V, body().mesh, body().inside, t);
  int expected_min = 0, expected_max = 0;
  for (int v = 0; v < g.V.rows(); ++v) {
    expected_min += g.V(v, 1) > 0.55 * 1.01;
    expected_max += g.V(v, 1) > 0.45 * 1.01;
  }
  EXPECT_GE(m.loading_vertices, expected_min);
  EXPECT_LE(m.loading_vertices, expected_max);
  EXPECT_NEAR(m.loading_contact_mm, 10, 1);
  // No regions: nothing reported.
  const gf::FitMetrics none = gf::measure_fit(g, g.V, body().mesh, body().inside, gf::VecX());
  EXPECT_EQ(none.loading_vertices, 0);
  EXPECT_EQ(none.loading_contact_mm, 0);
}

TEST(MeasureFit, BadInputThrows) {
  const gf::TriMesh g = gf::test::uv_sphere(1.02, 6, 8);
  gf::MatX3 short_fit = g.V.topRows(3);
  EXPECT_THROW(gf::measure_fit(g, short_fit, body().mesh, body().inside, gf::VecX()), gf::Error);
  gf::MatX3 nan_fit = g.V;
  nan_fit(2, 1) = std::nan("");
  EXPECT_THROW(gf::measure_fit(g, nan_fit, body().mesh, body().inside, gf::VecX()), gf::Error);
  EXPECT_THROW(gf::measure_fit(g, g.V, body().mesh, body().inside, gf::VecX::Zero(3)), gf::Error);
  const gf::InsideTest empty;
  EXPECT_THROW(gf::measure_fit(g, g.V, body().mesh, empty, gf::VecX()), gf::Error);
}

}  // namespace

namespace {

// A flat grid in the xz plane, n x n quads of side h, centred on the origin.
gf::TriMesh grid(int n, double h) {
  gf::TriMesh g;
  g.V.resize((n + 1) * (n + 1), 3);
  g.F.resize(2 * n * n, 3);
  for (int i = 0; i <= n; ++i)
    for (int j = 0; j <= n; ++j) g.V.row(i * (n + 1) + j) = Vec3((i - n / 2.0) * h, 0, (j - n / 2.0) * h).transpose();
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const int a = i * (n + 1) + j, b = a + 1, c = a + n + 2, d = a + n + 1;
      g.F.row(2 * (i * n + j)) = Eigen::Vector3i(a, b, c).transpose();
      g.F.row(2 * (i * n + j) + 1) = Eigen::Vector3i(a, c, d).transpose();
    }
  return g;
}

}  // namespace

TEST(FlippedFacesLocal, FollowsTheClothAroundAFace) {
  const gf::TriMesh g = grid(20, 0.01);
  // Turned 90 degrees as a whole (a thigh in a seated pose): nothing flips locally, every face
  // does in world space.
  gf::MatX3 turned(g.V.rows(), 3);
  for (int i = 0; i < g.V.rows(); ++i) turned.row(i) = Vec3(g.V(i, 0), -g.V(i, 2), g.V(i, 1) + 0.3).transpose();
  EXPECT_EQ(gf::flipped_faces_local(g.F, g.V, turned), 0);
  gf::MatX3 upside = g.V;
  upside.col(1) = -upside.col(1);
  upside.col(0) = -upside.col(0);   // a half turn about z: still no fold
  EXPECT_EQ(gf::flipped_faces_local(g.F, g.V, upside), 0);
  EXPECT_EQ(gf::flipped_faces(g.F, g.V, turned), int(g.F.rows()));
  // A spike: one vertex pushed through the sheet turns its faces over.
  gf::MatX3 spiked = g.V;
  const int centre = 10 * 21 + 10;
  spiked.row(centre) += Vec3(0.03, 0, 0.03).transpose();   // moved across its neighbours
  EXPECT_GE(gf::flipped_faces_local(g.F, g.V, spiked), 2);
  EXPECT_LE(gf::flipped_faces_local(g.F, g.V, spiked), 6);
}

TEST(CrossingEdges, CountsEdgesThroughTriangles) {
  const gf::TriMesh sheet = grid(10, 0.02);   // y = 0, 0.2 m wide
  gf::TriangleBvh sheet_bvh(sheet);
  // Two vertical sticks: one through the sheet, one beside it; one lying in y = 0.01.
  gf::MatX3 V(6, 3);
  V << 0.001, -0.05, 0.003, 0.001, 0.05, 0.003,   // through
      0.5, -0.05, 0, 0.5, 0.05, 0,               // beside
      -0.05, 0.01, 0, 0.05, 0.01, 0;             // above
  gf::MatX3i F(2, 3);
  F << 0, 1, 2, 3, 4, 5;   // edges 0-1, 1-2, 2-0, 3-4, 4-5, 5-3
  // 0-1 crosses; 1-2 and 2-0 run from above or below out to x = 0.5 (2-0 crosses at x ~ 0.25?
  // no: the sheet ends at x = 0.1, and 2-0 passes y = 0 at x ~ 0.25); 5-3 and 3-4: 3-4 is the
  // lone stick beside it, 4-5 and 5-3 join (0.5, +-0.05) to (0.05, 0.01), crossing y = 0 at x ~ 0.16.
  EXPECT_EQ(gf::crossing_edges(V, F, sheet_bvh), 1);
}

TEST(NewSelfCrossings, CountsOnlyThoseTheDesignDidNotHave) {
  // Two parallel sheets; the fit pushes a corner of the lower one up through the upper one.
  gf::TriMesh a = grid(4, 0.05), b = grid(4, 0.05);
  b.V.col(1).array() += 0.02;
  const gf::TriMesh two = gf::test::concat(a, b);
  gf::MatX3 fitted = two.V;
  EXPECT_EQ(gf::new_self_crossing_edges(two.F, two.V, gf::TriangleBvh(gf::TriMesh{fitted, two.F})), 0);
  fitted(12, 1) = 0.05;   // the centre vertex of the lower sheet, 3 cm over the upper one
  const int fresh = gf::new_self_crossing_edges(two.F, two.V, gf::TriangleBvh(gf::TriMesh{fitted, two.F}));
  EXPECT_GE(fresh, 4);   // its edges now pass up through the upper sheet
  // The same crossings in the design count as none.
  EXPECT_EQ(gf::new_self_crossing_edges(two.F, fitted, gf::TriangleBvh(gf::TriMesh{fitted, two.F})), 0);
}
