// The body's outer surface (body_outer_surface.h) on two boxes that cut into each other, a
// torso and an arm pressed into its side, as a posed body's parts do: which skin is buried
// (known exactly), and a fit against the union that leaves the cloth outside both boxes.
#include <gtest/gtest.h>

#include <map>
#include <tuple>

#include "body_outer_surface.h"
#include "local_adjust.h"
#include "mesh_geometry.h"
#include "metrics.h"
#include "test_meshes.h"

namespace {

using gf::MatX3;
using gf::Vec3;

// A watertight box from lo to hi, each face a grid of n[axis] cells along each axis,
// counter-clockwise seen from outside.
gf::TriMesh grid_box(const Vec3& lo, const Vec3& hi, const Eigen::Vector3i& n) {
  std::map<std::tuple<int, int, int>, int> id;
  std::vector<Vec3> V;
  std::vector<Eigen::Vector3i> F;
  auto vertex = [&](int i, int j, int k) {
    const auto [it, fresh] = id.try_emplace({i, j, k}, int(V.size()));
    if (fresh) V.push_back(lo + Vec3(double(i) / n[0], double(j) / n[1], double(k) / n[2]).cwiseProduct(hi - lo));
    return it->second;
  };
  for (int axis = 0; axis < 3; ++axis)
    for (int side = 0; side < 2; ++side) {
      const int u = (axis + 1) % 3, w = (axis + 2) % 3;   // u x w = axis
      for (int a = 0; a < n[u]; ++a)
        for (int b = 0; b < n[w]; ++b) {
          int c[4];
          const int du[4] = {0, 1, 1, 0}, dw[4] = {0, 0, 1, 1};
          for (int q = 0; q < 4; ++q) {
            int ijk[3];
            ijk[axis] = side * n[axis];
            ijk[u] = a + du[q];
            ijk[w] = b + dw[q];
            c[q] = vertex(ijk[0], ijk[1], ijk[2]);
          }
          if (side == 1) {
            F.emplace_back(c[0], c[1], c[2]);
            F.emplace_back(c[0], c[2], c[3]);
          } else {
            F.emplace_back(c[0], c[2], c[1]);
            F.emplace_back(c[0], c[3], c[2]);
          }
        }
    }
  gf::TriMesh m;
  m.V.resize(int(V.size()), 3);
  for (size_t i = 0; i < V.size(); ++i) m.V.row(int(i)) = V[i].transpose();
  m.F.resize(int(F.size()), 3);
  for (size_t i = 0; i < F.size(); ++i) m.F.row(int(i)) = F[i].transpose();
  return m;
}

struct Box {
  Vec3 lo, hi;
  bool strictly_contains(const Vec3& p) const {
    return (p.array() > lo.array()).all() && (p.array() < hi.array()).all();
  }
};

// A torso 24 x 16 cm, and an arm 8 x 9 cm beside it, cutting 2 cm into its side.
const Box kTorso{Vec3(-0.12, 0.0, -0.08), Vec3(0.12, 1.0, 0.08)};
const Box kArm{Vec3(0.10, 0.105, -0.045), Vec3(0.18, 0.895, 0.045)};

gf::TriMesh torso_mesh() { return grid_box(kTorso.lo, kTorso.hi, Eigen::Vector3i(12, 50, 8)); }
gf::TriMesh arm_mesh() { return grid_box(kArm.lo, kArm.hi, Eigen::Vector3i(4, 40, 4)); }

struct Body {
  gf::TriMesh mesh;
  gf::InsideTest inside;
  MatX3 normals;
  gf::BodyOuterSurface outer;
  explicit Body(const gf::TriMesh& m)
      : mesh(m), inside(m), normals(gf::vertex_normals(m.V, m.F)), outer(gf::body_outer_surface(m, inside, normals)) {}
};

// Open tube around the Y axis hugging the torso's section, 3% inside it, y in [0.3, 0.7]: it
// cuts into the torso's corners and through the arm where it enters the torso.
gf::TriMesh tight_tube() {
  const int rings = 16, segments = 64;
  gf::TriMesh m;
  m.V.resize((rings + 1) * segments, 3);
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double th = 2 * M_PI * j / segments, c = std::cos(th), s = std::sin(th);
      const double r = 0.97 * std::min(0.12 / std::max(std::abs(c), 1e-9), 0.08 / std::max(std::abs(s), 1e-9));
      m.V.row(i * segments + j) << r * c, 0.3 + 0.4 * i / rings, -r * s;
    }
  m.F.resize(2 * rings * segments, 3);
  gf::test::tube_faces(m.F, rings, segments);
  return m;
}

// The faces of `part` outside the other box: the part's share of the union's surface.
gf::TriangleBvh outer_faces(const gf::TriMesh& part, const Box& other) {
  std::vector<int> keep;
  for (int f = 0; f < part.F.rows(); ++f) {
    const Vec3 c = (part.V.row(part.F(f, 0)) + part.V.row(part.F(f, 1)) + part.V.row(part.F(f, 2))) / 3.0;
    if (!other.strictly_contains(c)) keep.push_back(f);
  }
  gf::TriMesh m{part.V, gf::MatX3i(int(keep.size()), 3)};
  for (size_t i = 0; i < keep.size(); ++i) m.F.row(int(i)) = part.F.row(keep[i]);
  return gf::TriangleBvh(m);
}

double min_signed_distance(const MatX3& X, const gf::InsideTest& inside) {
  double m = 1e30;
  for (int i = 0; i < X.rows(); ++i) m = std::min(m, inside.signed_distance(X.row(i)));
  return m;
}

TEST(BodyOuterSurface, BuriedSkinIsWhatLiesInsideTheOtherPart) {
  const gf::TriMesh torso = torso_mesh(), arm = arm_mesh();
  const Body body(gf::test::concat(torso, arm));
  const int nt = int(torso.V.rows());
  int expected = 0;
  for (int v = 0; v < body.mesh.V.rows(); ++v) {
    const Vec3 p = body.mesh.V.row(v);
    const bool buried = v < nt ? kArm.strictly_contains(p) : kTorso.strictly_contains(p);
    expected += buried;
    EXPECT_EQ(body.outer.vertex_buried(v), buried) << "vertex " << v << " at " << p.transpose();
  }
  EXPECT_GT(expected, 100);
  EXPECT_EQ(body.outer.buried_vertices, expected);
  // A triangle is buried when all its corners are; the skip flags are those.
  int triangles = 0;
  for (int f = 0; f < body.mesh.F.rows(); ++f) {
    const bool all = body.outer.vertex_buried(body.mesh.F(f, 0)) && body.outer.vertex_buried(body.mesh.F(f, 1)) &&
                     body.outer.vertex_buried(body.mesh.F(f, 2));
    EXPECT_EQ(body.outer.buried_triangle[size_t(f)] != 0, all);
    triangles += all;
  }
  EXPECT_GT(triangles, 0);
  EXPECT_EQ(body.outer.triangle_skip(), body.outer.buried_triangle.data());
  // Either box alone, or the two apart, has nothing buried.
  const Body alone(torso);
  EXPECT_EQ(alone.outer.buried_vertices, 0);
  EXPECT_EQ(alone.outer.triangle_skip(), nullptr);
  gf::TriMesh apart = arm;
  apart.V.col(0).array() += 0.1;
  EXPECT_EQ(Body(gf::test::concat(torso, apart)).outer.buried_vertices, 0);
}

// Fitted as a tight garment is: loading regions over the whole body (t = 1 at every vertex).
MatX3 fit_on(const Body& body, const gf::TriMesh& garment, const gf::BodyOuterSurface* outer) {
  gf::AdjustOptions options;
  options.resolve_edge_contacts = true;
  gf::LocalAdjuster adjuster;
  adjuster.precompute(garment);
  gf::AdjustReport report;
  return adjuster.adjust(garment.V, body.mesh, body.inside, body.normals, gf::VecX::Ones(body.mesh.V.rows()),
                         options, {}, &report, outer);
}

TEST(BodyOuterSurface, ClothFittedOnTwoBoxesLiesOutsideTheirUnion) {
  const gf::TriMesh torso = torso_mesh(), arm = arm_mesh();
  const Body body(gf::test::concat(torso, arm));
  const gf::TriMesh garment = tight_tube();
  const gf::InsideTest torso_inside(torso), arm_inside(arm);
  ASSERT_LT(min_signed_distance(garment.V, torso_inside), -0.003);
  ASSERT_LT(min_signed_distance(garment.V, arm_inside), -0.01);
  const MatX3 X = fit_on(body, garment, &body.outer);
  // No cloth vertex inside either box ...
  EXPECT_GE(min_signed_distance(X, torso_inside), -0.001);
  EXPECT_GE(min_signed_distance(X, arm_inside), -0.001);
  // ... and no cloth edge through the faces of either that are outside the other.
  EXPECT_EQ(gf::crossing_edges(X, garment.F, outer_faces(torso, kArm)), 0);
  EXPECT_EQ(gf::crossing_edges(X, garment.F, outer_faces(arm, kTorso)), 0);
  // The cloth went round the arm: out to its far side.
  EXPECT_GT(X.col(0).maxCoeff(), kArm.hi.x());
  // The metrics say so too, and do not count the skin between the two as skin to cover.
  const gf::FitMetrics m = gf::measure_fit(garment, X, body.mesh, body.inside, gf::VecX(), nullptr, &body.outer);
  EXPECT_EQ(m.garment_inside_body, 0.0);
  EXPECT_EQ(m.body_crossing_edges, 0);
  EXPECT_EQ(m.body_poking_through, 0.0);
  EXPECT_EQ(m.body_buried_vertices, body.outer.buried_vertices);

  // Fitted against every triangle, the cloth matched onto the torso's side inside the arm is
  // held there: it stays in the arm and crosses its faces.
  const MatX3 plain = fit_on(body, garment, nullptr);
  EXPECT_LT(min_signed_distance(plain, arm_inside), -0.01);
  EXPECT_GT(gf::crossing_edges(plain, garment.F, outer_faces(arm, kTorso)), 10);
}

TEST(BodyOuterSurface, MetricsSkipBuriedSkinAndCountEdgesThroughItApart) {
  const gf::TriMesh torso = torso_mesh(), arm = arm_mesh();
  const Body body(gf::test::concat(torso, arm));
  // One cloth edge inside the overlap (through the torso's buried side, not its outer faces),
  // one through the torso's front: the first is counted apart.
  gf::TriMesh cloth;
  cloth.V.resize(6, 3);
  // (Off the boxes' grid lines and diagonals, so that each crossing is inside one face.)
  cloth.V << 0.11, 0.505, 0.011,  0.13, 0.505, 0.011,  0.11, 0.525, 0.011,   // across x = 0.12
      0.005, 0.507, 0.07,  0.005, 0.507, 0.09,  0.025, 0.507, 0.09;         // across z = 0.08
  cloth.F.resize(2, 3);
  cloth.F << 0, 1, 2, 3, 4, 5;
  const gf::FitMetrics with = gf::measure_fit(cloth, cloth.V, body.mesh, body.inside, gf::VecX(), nullptr, &body.outer);
  const gf::FitMetrics without = gf::measure_fit(cloth, cloth.V, body.mesh, body.inside, gf::VecX());
  EXPECT_EQ(without.body_crossing_edges, 4);   // two edges of each triangle cross a face
  EXPECT_EQ(with.body_crossing_edges, 2);
  EXPECT_EQ(with.body_crossing_edges_buried, 2);
  EXPECT_EQ(without.body_buried_vertices, 0);
  EXPECT_EQ(with.body_buried_vertices, body.outer.buried_vertices);
  // An outer surface of another mesh is refused.
  const Body alone(torso);
  EXPECT_THROW(gf::measure_fit(cloth, cloth.V, body.mesh, body.inside, gf::VecX(), nullptr, &alone.outer), gf::Error);
}

}  // namespace
