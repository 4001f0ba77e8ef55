// The drape (drape.h) on cases with known answers: a cloth dropped on a sphere, a cloth hanging
// from two corners, a tube skirt on a cylinder, a cloth thrown at a finger.
#include <gtest/gtest.h>

#include <cmath>

#include "drape.h"
#include "laplacian.h"
#include "test_meshes.h"

namespace gf {
namespace {

// Square cloth in the XZ plane at height y, side `size`, cells x cells, centred on (cx, cz).
// Diagonals mirror across both centre lines, so the mesh is symmetric under x -> -x and z -> -z.
TriMesh square_cloth(double size, int cells, double y, double cx = 0, double cz = 0) {
  TriMesh m;
  const int k = cells + 1;
  m.V.resize(k * k, 3);
  for (int i = 0; i < k; ++i)
    for (int j = 0; j < k; ++j)
      m.V.row(i * k + j) = Vec3(cx + size * (double(j) / cells - 0.5), y, cz + size * (double(i) / cells - 0.5));
  m.F.resize(2 * cells * cells, 3);
  int f = 0;
  for (int i = 0; i < cells; ++i)
    for (int j = 0; j < cells; ++j) {
      const int a = i * k + j, b = a + 1, c = a + k, d = c + 1;
      // Normals up (+Y): counter-clockwise seen from above.
      if ((i < cells / 2) == (j < cells / 2)) {
        m.F.row(f++) << a, c, d;
        m.F.row(f++) << a, d, b;
      } else {
        m.F.row(f++) << a, c, b;
        m.F.row(f++) << b, c, d;
      }
    }
  return m;
}

// Closed cylinder about an axis through `centre` along x (axis 0) or y (axis 1), capped.
TriMesh capped_cylinder(double radius, double length, int segments, int rings, int axis,
                        const Vec3& centre = Vec3::Zero()) {
  TriMesh m;
  const int nv = segments * (rings + 1) + 2;
  m.V.resize(nv, 3);
  auto place = [&](double along, double a, double r) {
    Vec3 p;
    if (axis == 1) p = Vec3(r * std::cos(a), along, -r * std::sin(a));
    else p = Vec3(along, r * std::cos(a), r * std::sin(a));
    return Vec3(p + centre);
  };
  for (int r = 0; r <= rings; ++r)
    for (int s = 0; s < segments; ++s)
      m.V.row(r * segments + s) = place(-0.5 * length + length * r / rings, 2 * M_PI * s / segments, radius);
  const int bottom = nv - 2, top = nv - 1;
  m.V.row(bottom) = place(-0.5 * length, 0, 0);
  m.V.row(top) = place(0.5 * length, 0, 0);
  std::vector<Eigen::Vector3i> f;
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int a = r * segments + s, b = r * segments + (s + 1) % segments, c = a + segments, d = b + segments;
      f.emplace_back(a, b, d);
      f.emplace_back(a, d, c);
    }
  for (int s = 0; s < segments; ++s) {
    f.emplace_back(bottom, (s + 1) % segments, s);
    f.emplace_back(top, rings * segments + s, rings * segments + (s + 1) % segments);
  }
  m.F.resize(int(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) m.F.row(int(i)) = f[i].transpose();
  // Outward orientation: flip every face if the volume came out negative.
  double vol = 0;
  for (int i = 0; i < m.F.rows(); ++i)
    vol += Vec3(m.V.row(m.F(i, 0))).dot(Vec3(m.V.row(m.F(i, 1))).cross(Vec3(m.V.row(m.F(i, 2)))));
  if (vol < 0) m.F.col(1).swap(m.F.col(2));
  return m;
}

// Open tube about the y axis: rings from y0 (bottom) to y1, radius per ring.
TriMesh tube(double y0, double y1, int rings, int segments, double radius_bottom, double radius_top) {
  TriMesh m;
  m.V.resize((rings + 1) * segments, 3);
  for (int r = 0; r <= rings; ++r) {
    const double t = double(r) / rings, rad = radius_bottom + t * (radius_top - radius_bottom);
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * M_PI * s / segments;
      m.V.row(r * segments + s) = Vec3(rad * std::cos(a), y0 + t * (y1 - y0), -rad * std::sin(a));
    }
  }
  m.F.resize(2 * rings * segments, 3);
  int f = 0;
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int a = r * segments + s, b = r * segments + (s + 1) % segments, c = a + segments, d = b + segments;
      m.F.row(f++) << a, b, d;
      m.F.row(f++) << a, d, c;
    }
  return m;
}

int vertices_inside(const InsideTest& body, const MatX3& X) {
  int n = 0;
  for (int i = 0; i < X.rows(); ++i) n += body.signed_distance(X.row(i)) < 0;
  return n;
}

TEST(Drape, SquareClothSettlesOnASphereSymmetricallyWithNothingInside) {
  const TriMesh sphere = test::uv_sphere(0.2, 24, 48);
  const InsideTest body(sphere);
  const int cells = 24;
  const TriMesh cloth = square_cloth(0.6, cells, 0.22);
  DrapeOptions o;
  o.max_steps = 400;
  Drape d;
  d.precompute(cloth, VecX(), &body, o);
  d.start(cloth.V);
  int worst_crossings = 0, worst_inside = 0;
  for (int s = 0; s < o.max_steps && !d.step(); ++s) {
    if (s % 10 == 0) {
      worst_crossings = std::max(worst_crossings, d.body_crossing_edges(d.positions()));
      worst_inside = std::max(worst_inside, vertices_inside(body, d.positions()));
    }
  }
  const MatX3& X = d.positions();
  EXPECT_EQ(worst_crossings, 0);
  EXPECT_EQ(worst_inside, 0);
  EXPECT_EQ(d.body_crossing_edges(X), 0);
  EXPECT_EQ(vertices_inside(body, X), 0);
  // It drapes: the corners fall well below the top of the sphere.
  const int k = cells + 1;
  EXPECT_LT(X(0, 1), 0.05);
  EXPECT_LT(X(k * k - 1, 1), 0.05);
  // The centre stays on top of the sphere.
  EXPECT_NEAR(X((k / 2) * k + k / 2, 1), 0.2 + o.thickness_m, 0.004);
  // Symmetric: folds form where the cloth buckles, which breaks the mirror symmetry of single
  // vertices (as in any cloth), but the drape as a whole stays centred and even: the centroid
  // over the top of the sphere, the four corners at one height, the extents equal each way.
  Vec3 centroid = X.colwise().mean();
  double corner_lo = 1, corner_hi = -1;
  for (const int c : {0, k - 1, k * (k - 1), k * k - 1}) {
    corner_lo = std::min(corner_lo, X(c, 1));
    corner_hi = std::max(corner_hi, X(c, 1));
  }
  const Vec3 lo = X.colwise().minCoeff(), hi = X.colwise().maxCoeff();
  const double asym = std::max(std::abs(centroid.x()), std::abs(centroid.z()));
  EXPECT_LT(corner_hi - corner_lo, 0.03);   // where a fold lifts one a little
  EXPECT_LT(std::abs(hi.x() + lo.x()), 0.025);
  EXPECT_LT(std::abs(hi.z() + lo.z()), 0.025);
  std::printf("centroid %.1f %.1f mm, corners %.1f mm apart, extents off by %.1f %.1f mm\n", centroid.x() * 1000,
              centroid.z() * 1000, (corner_hi - corner_lo) * 1000, (hi.x() + lo.x()) * 1000, (hi.z() + lo.z()) * 1000);
  EXPECT_LT(asym, 0.01);
  std::printf("sphere: %d steps, %.1f ms (max step %.2f ms), residual speed %.4f m/s, asymmetry %.2f mm\n",
              d.report().steps, d.report().ms, d.report().max_step_ms, d.report().residual_speed_m_s, asym * 1000);
}

// Cloth 0.5 m square pinned at the two corners of its edge z = -0.25.
constexpr int kHangCells = 8;
struct Hanging {
  TriMesh cloth = square_cloth(0.5, kHangCells, 1.0);
  VecX pins = VecX::Zero((kHangCells + 1) * (kHangCells + 1));
  Hanging() { pins[0] = pins[kHangCells] = 1; }
};

MatX3 hang(const MatX3& start, int* steps, std::vector<double>* energy = nullptr) {
  Hanging h;
  DrapeOptions o;
  o.max_steps = 4000;
  o.pin_stiffness = 1e4;
  o.max_step_motion_m = 0.05;
  o.rest_speed_m_s = 0.0001;
  o.iterations = 10;   // converged further than the default: the shape at rest is the test
  // A stiff fabric (felt): a limp one hung from two corners buckles out of its plane at the
  // bottom, to the side it came from, so that it has two shapes at rest, as a real one does.
  o.bend_stiffness = 2e-3;
  Drape d;
  d.precompute(h.cloth, h.pins, nullptr, o);
  d.start(start);
  // The pins 1% further apart than the cloth is wide: the top edge is taut, so the sheet has
  // one shape at rest (with slack it could bow to either side, as a real one does).
  MatX3 pins = h.cloth.V;
  pins(0, 0) -= 0.0025;
  pins(kHangCells, 0) += 0.0025;
  d.set_pin_targets(pins);
  if (energy) energy->push_back(d.energy());
  while (d.report().steps < o.max_steps && !d.step())
    if (energy) energy->push_back(d.energy());
  *steps = d.report().steps;
  EXPECT_TRUE(d.report().at_rest);
  return d.positions();
}

TEST(Drape, ClothPinnedAtTwoCornersConvergesToOneShapeFromTwoStarts) {
  Hanging h;
  // Start 1: flat and horizontal. Start 2: turned 60 degrees down about the line of the pins
  // and waved across. (Both on the same side: a sheet hung from two corners buckles out of its
  // plane, towards the side it came from, as a real one does.)
  MatX3 flat = h.cloth.V, turned = h.cloth.V;
  for (int i = 0; i < turned.rows(); ++i) {
    const double dz = h.cloth.V(i, 2) + 0.25, a = M_PI / 3;
    const double wave = 0.03 * std::sin(2 * M_PI * (h.cloth.V(i, 0) + 0.25) / 0.5) * dz / 0.5;
    turned(i, 1) = 1.0 - dz * std::sin(a) + wave;
    turned(i, 2) = -0.25 + dz * std::cos(a);
  }
  int s1 = 0, s2 = 0;
  const MatX3 a = hang(flat, &s1), b = hang(turned, &s2);
  int worst = 0;
  const double diff = (a - b).rowwise().norm().maxCoeff(&worst);
  std::printf("hanging: %d and %d steps, largest difference %.2f mm at vertex %d (%.3f %.3f %.3f)\n", s1, s2, diff * 1000,
              worst, a(worst, 0), a(worst, 1), a(worst, 2));
  EXPECT_LT(diff, 0.015);   // 3% of the cloth's length: both creep to rest from opposite sides
  // It hangs: the free edge is about a cloth's length below the pins.
  EXPECT_LT(a(kHangCells * (kHangCells + 1) + kHangCells / 2, 1), 1.0 - 0.4);
}

TEST(Drape, EnergyDecreasesOverTheSteps) {
  Hanging h;
  int steps = 0;
  std::vector<double> e;
  hang(h.cloth.V, &steps, &e);
  ASSERT_GT(e.size(), 10u);
  EXPECT_LT(e.back(), e.front());
  // Implicit Euler dissipates: no step gains more than a trace of the energy lost so far.
  const double scale = e.front() - e.back();
  int rises = 0;
  for (size_t i = 1; i < e.size(); ++i) rises += e[i] > e[i - 1] + 1e-3 * scale;
  EXPECT_EQ(rises, 0);
}

TEST(Drape, TubeSkirtOnACylinderHangsStraight) {
  const TriMesh body = capped_cylinder(0.15, 1.2, 48, 24, 1, Vec3(0, 0.6, 0));
  const InsideTest inside(body);
  const int rings = 20, segments = 48;
  const TriMesh skirt = tube(0.5, 1.0, rings, segments, 0.165, 0.165);
  // Starts flared (a cone: the hem at twice the radius), held at the waist ring.
  const TriMesh flared = tube(0.5, 1.0, rings, segments, 0.3, 0.165);
  VecX pins = VecX::Zero(skirt.V.rows());
  for (int s = 0; s < segments; ++s) pins[rings * segments + s] = 1;
  DrapeOptions o;
  o.max_steps = 600;
  Drape d;
  d.precompute(skirt, pins, &inside, o);
  d.start(flared.V);
  d.set_pin_targets(skirt.V);
  d.run();
  const MatX3& X = d.positions();
  EXPECT_EQ(d.body_crossing_edges(X), 0);
  EXPECT_EQ(vertices_inside(inside, X), 0);
  // The hem hangs straight below the waist: its radius close to the rest radius, centred, and
  // no higher than the length of the skirt allows.
  double rmin = 1, rmax = 0, cx = 0, cz = 0, ymax = -1;
  for (int s = 0; s < segments; ++s) {
    const Vec3 p = X.row(s);
    const double r = std::hypot(p.x(), p.z());
    rmin = std::min(rmin, r), rmax = std::max(rmax, r);
    cx += p.x() / segments, cz += p.z() / segments;
    ymax = std::max(ymax, p.y());
  }
  std::printf("tube: %d steps, hem radius %.1f-%.1f mm, hem top %.3f m\n", d.report().steps, rmin * 1000, rmax * 1000, ymax);
  EXPECT_GT(rmin, 0.15);
  EXPECT_LT(rmax, 0.185);
  EXPECT_LT(std::hypot(cx, cz), 0.005);
  EXPECT_LT(ymax, 0.52);
}

TEST(Drape, ClothThrownFastAtAFingerNeverPassesThroughIt) {
  const TriMesh finger = capped_cylinder(0.007, 0.2, 16, 20, 0);
  const InsideTest inside(finger);
  const TriMesh cloth = square_cloth(0.12, 24, 0.03);
  MatX3 v0 = MatX3::Zero(cloth.V.rows(), 3);
  v0.col(1).setConstant(-10.0);   // 10 m/s downwards
  DrapeOptions o;
  o.max_steps = 200;
  Drape d;
  d.precompute(cloth, VecX(), &inside, o);
  d.start(cloth.V, v0);
  int crossings = 0, inside_count = 0;
  while (d.report().steps < o.max_steps && !d.step()) {
    crossings += d.body_crossing_edges(d.positions());
    inside_count += vertices_inside(inside, d.positions());
  }
  EXPECT_EQ(crossings, 0);
  EXPECT_EQ(inside_count, 0);
  // It caught on the finger: the centre of the cloth rests on top of it.
  const int k = 25;
  EXPECT_GT(d.positions()((k / 2) * k + k / 2, 1), 0.0);
}


// Bending lagged on the right-hand side (the default for cloth) and bending in the matrix solve
// for the same fixed point: the tube skirt comes to the same rest, with a sparser factor.
TEST(Drape, BendingOutOfTheMatrixRestsWhereBendingInItDoes) {
  const TriMesh body = capped_cylinder(0.15, 1.2, 48, 24, 1, Vec3(0, 0.6, 0));
  const InsideTest inside(body);
  const int rings = 20, segments = 48;
  const TriMesh skirt = tube(0.5, 1.0, rings, segments, 0.165, 0.165);
  const TriMesh flared = tube(0.5, 1.0, rings, segments, 0.25, 0.165);
  VecX pins = VecX::Zero(skirt.V.rows());
  for (int s = 0; s < segments; ++s) pins[rings * segments + s] = 1;
  auto rest = [&](double ratio, DrapeReport* report) {
    DrapeOptions o;
    o.max_steps = 600;
    o.bending_out_of_matrix_ratio = ratio;
    Drape d;
    d.precompute(skirt, pins, &inside, o);
    d.start(flared.V);
    d.set_pin_targets(skirt.V);
    *report = d.run();
    return MatX3(d.positions());
  };
  DrapeReport lagged, in_matrix;
  const MatX3 a = rest(DrapeOptions().bending_out_of_matrix_ratio, &lagged), b = rest(0, &in_matrix);
  EXPECT_FALSE(lagged.bending_in_matrix);
  EXPECT_TRUE(in_matrix.bending_in_matrix);
  EXPECT_LT(lagged.factor_nonzeros, in_matrix.factor_nonzeros);
  EXPECT_TRUE(lagged.at_rest);
  EXPECT_TRUE(in_matrix.at_rest);
  const double diff = (a - b).rowwise().norm().maxCoeff();
  std::printf("bending lagged: %d steps, L %ld non-zeros; in the matrix: %d steps, L %ld; largest difference %.2f mm\n",
              lagged.steps, lagged.factor_nonzeros, in_matrix.steps, in_matrix.factor_nonzeros, diff * 1000);
  EXPECT_LT(diff, 0.003);
}

// Far from the body the motion bound does not slow the cloth (no point of it can reach the body
// within the step); near it, it does, and nothing passes through.
TEST(Drape, ClothFallsFreelyFarFromTheBodyAndLandsWithNothingInside) {
  const TriMesh sphere = test::uv_sphere(0.1, 24, 48);
  const InsideTest body(sphere);
  const TriMesh cloth = square_cloth(0.3, 30, 0.6);   // edges of 1 cm, 0.5 m above the sphere
  DrapeOptions o;
  o.max_steps = 300;
  Drape d;
  d.precompute(cloth, VecX(), &body, o);
  d.start(cloth.V);
  int crossings = 0, inside_count = 0;
  while (d.report().steps < o.max_steps && !d.step()) {
    crossings += d.body_crossing_edges(d.positions());
    inside_count += vertices_inside(body, d.positions());
  }
  std::printf("free fall: %d steps, largest motion in a step %.1f mm (bound near the body %.1f mm)\n", d.report().steps,
              d.report().max_motion_m * 1000, o.max_step_motion_m * 1000);
  EXPECT_GT(d.report().max_motion_m, 2 * o.max_step_motion_m);
  EXPECT_EQ(crossings, 0);
  EXPECT_EQ(inside_count, 0);
  // Caught on top of the sphere (a fold may lift the centre a little), the corners lower.
  const int k = 31;
  const MatX3& X = d.positions();
  EXPECT_GT(X((k / 2) * k + k / 2, 1), 0.1);
  EXPECT_LT(X((k / 2) * k + k / 2, 1), 0.13);
  EXPECT_LT(X(0, 1), X((k / 2) * k + k / 2, 1) - 0.02);   // the corners hang lower
  EXPECT_LT(X(k * k - 1, 1), X((k / 2) * k + k / 2, 1) - 0.02);
}

// The damping grows only where the energy stalls after the fall (DrapeOptions::damping_growth):
// a cloth falling freely falls exactly as with constant damping.
TEST(Drape, AdaptiveDampingLeavesAFreeFallAlone) {
  const TriMesh cloth = square_cloth(0.4, 8, 1.0);
  MatX3 fall[2];
  for (const int adaptive : {0, 1}) {
    DrapeOptions o;
    o.damping_growth = adaptive ? 0.05 : 0.0;
    o.max_step_motion_m = 1;   // nothing to tunnel through
    Drape d;
    d.precompute(cloth, VecX(), nullptr, o);
    d.start(cloth.V);
    for (int s = 0; s < 30; ++s) d.step();
    fall[adaptive] = d.positions();
  }
  EXPECT_LT(fall[0].col(1).maxCoeff(), 1.0 - 0.3);   // it fell (about 0.5 m in 1 s, less the damping)
  EXPECT_LT((fall[0] - fall[1]).cwiseAbs().maxCoeff(), 1e-12);
}

// A shallow cap (curved up at rest) started pressed in, as a dent: the mirror image, an isometry
// of it with the same edge lengths and curvature lengths, so only the side of the curvature tells
// them apart. Bending springs it back.
TEST(Drape, DentedCapSpringsBackToItsRestSide) {
  TriMesh cap = square_cloth(0.2, 12, 0.0);
  const double sphere_radius = 0.5;
  for (int i = 0; i < cap.V.rows(); ++i)
    cap.V(i, 1) = -(cap.V(i, 0) * cap.V(i, 0) + cap.V(i, 2) * cap.V(i, 2)) / (2 * sphere_radius);
  MatX3 dent = cap.V;
  dent.col(1) *= -1;
  DrapeOptions o;
  o.gravity_m_s2 = 0;
  o.bend_stiffness = 2e-3;
  o.max_step_motion_m = 1;
  Drape d;
  d.precompute(cap, VecX(), nullptr, o);
  d.start(dent);
  for (int s = 0; s < 300; ++s) d.step();
  const MatX3& X = d.positions();
  const int k = 13, centre = (k / 2) * k + k / 2;
  const double rim = (X(0, 1) + X(k - 1, 1) + X(k * (k - 1), 1) + X(k * k - 1, 1)) / 4;
  // At rest the centre lies 2 * 0.1^2 / (2 * 0.5) = 20 mm above the corners (a dome).
  EXPECT_GT(X(centre, 1) - rim, 0.015);
  std::printf("dented cap: centre %.1f mm above the corners (plain projective bending leaves it at -20)\n",
              (X(centre, 1) - rim) * 1000);
}

}  // namespace
}  // namespace gf
