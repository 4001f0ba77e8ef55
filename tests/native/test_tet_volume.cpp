// Tetrahedral volume (paper §4.2 steps 1-5) on procedural meshes: caps, flood fill, the Kuhn
// split and the barycentric encoding of garment vertices.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <random>

#include "tet_volume.h"
#include "test_meshes.h"

namespace {

using gf::MatX3;
using gf::MatX3i;
using gf::TriMesh;
using gf::Vec3;

const double kPi = 3.14159265358979323846;

// Open cylinder along +Y (a sleeve): `rings` rings of `segments` vertices, two boundary loops.
TriMesh tube(double radius, double length, int segments, int rings, Vec3 centre = Vec3::Zero()) {
  TriMesh m;
  m.V.resize(segments * rings, 3);
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * kPi * s / segments;
      m.V.row(r * segments + s) =
          (centre + Vec3(radius * std::cos(a), length * (double(r) / (rings - 1) - 0.5),
                         radius * std::sin(a)))
              .transpose();
    }
  m.F.resize(2 * segments * (rings - 1), 3);
  int f = 0;
  for (int r = 0; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int a = r * segments + s, b = r * segments + (s + 1) % segments;
      const int c = a + segments, d = b + segments;
      m.F.row(f++) << a, c, b;
      m.F.row(f++) << b, c, d;
    }
  return m;
}

// Closed UV sphere.
TriMesh sphere(double radius, int stacks, int slices, Vec3 centre = Vec3::Zero()) {
  TriMesh m;
  const int n = 2 + (stacks - 1) * slices;
  m.V.resize(n, 3);
  m.V.row(0) = (centre + Vec3(0, radius, 0)).transpose();
  m.V.row(n - 1) = (centre + Vec3(0, -radius, 0)).transpose();
  for (int i = 1; i < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      const double th = kPi * i / stacks, ph = 2 * kPi * j / slices;
      m.V.row(1 + (i - 1) * slices + j) =
          (centre + radius * Vec3(std::sin(th) * std::cos(ph), std::cos(th),
                                  std::sin(th) * std::sin(ph)))
              .transpose();
    }
  std::vector<Eigen::Vector3i> f;
  auto ring = [&](int i, int j) { return 1 + (i - 1) * slices + (j % slices); };
  for (int j = 0; j < slices; ++j) {
    f.emplace_back(0, ring(1, j + 1), ring(1, j));
    f.emplace_back(n - 1, ring(stacks - 1, j), ring(stacks - 1, j + 1));
  }
  for (int i = 1; i + 1 < stacks; ++i)
    for (int j = 0; j < slices; ++j) {
      f.emplace_back(ring(i, j), ring(i, j + 1), ring(i + 1, j));
      f.emplace_back(ring(i, j + 1), ring(i + 1, j + 1), ring(i + 1, j));
    }
  m.F.resize(int(f.size()), 3);
  for (size_t i = 0; i < f.size(); ++i) m.F.row(int(i)) = f[i].transpose();
  return m;
}


double signed_volume(const gf::TetVolume& vol, int t) {
  const Vec3 a = vol.V.row(vol.T(t, 0)), b = vol.V.row(vol.T(t, 1));
  const Vec3 c = vol.V.row(vol.T(t, 2)), d = vol.V.row(vol.T(t, 3));
  return (b - a).dot((c - a).cross(d - a)) / 6.0;
}

// The invariants every volume must satisfy.
void expect_valid_volume(const TriMesh& g, const gf::TetVolume& vol) {
  const double h = vol.voxel_size_m;
  ASSERT_EQ(vol.T.rows(), 6 * vol.valid_voxels);
  ASSERT_EQ(vol.garment_tet.size(), g.V.rows());
  // Positively oriented, each one sixth of a voxel.
  for (int t = 0; t < vol.T.rows(); ++t)
    ASSERT_NEAR(signed_volume(vol, t), h * h * h / 6, 1e-12 * h * h * h) << "tet " << t;
  // Conforming: every triangle is shared by at most two tets, with opposite orientations.
  std::map<std::array<int, 3>, std::vector<int>> faces;  // sorted face -> orientation signs
  const int opposite[4][3] = {{1, 2, 3}, {0, 3, 2}, {0, 1, 3}, {0, 2, 1}};
  for (int t = 0; t < vol.T.rows(); ++t)
    for (const auto& o : opposite) {
      std::array<int, 3> f = {vol.T(t, o[0]), vol.T(t, o[1]), vol.T(t, o[2])};
      // Orientation: parity of the permutation that sorts f.
      int sign = 1;
      for (int i = 0; i < 3; ++i)
        for (int j = i + 1; j < 3; ++j)
          if (f[i] > f[j]) sign = -sign;
      std::sort(f.begin(), f.end());
      faces[f].push_back(sign);
    }
  for (const auto& [f, signs] : faces) {
    ASSERT_LE(signs.size(), 2u);
    if (signs.size() == 2) {
      ASSERT_EQ(signs[0], -signs[1]);
    }
  }
  // No duplicated corner: nodes are distinct points.
  std::map<std::array<long, 3>, int> seen;
  for (int n = 0; n < vol.V.rows(); ++n) {
    const Vec3 q = (vol.V.row(n).transpose() - vol.origin) / h;
    const std::array<long, 3> key = {std::lround(q.x()), std::lround(q.y()), std::lround(q.z())};
    ASSERT_TRUE(seen.emplace(key, n).second) << "node " << n << " duplicates " << seen[key];
  }
  // Every garment vertex in one tet, weights in [0,1] summing to 1, decoding to itself.
  for (int v = 0; v < g.V.rows(); ++v) {
    ASSERT_GE(vol.garment_tet[v], 0);
    ASSERT_LT(vol.garment_tet[v], vol.T.rows());
    for (int k = 0; k < 4; ++k) {
      ASSERT_GE(vol.garment_bary(v, k), 0.0);
      ASSERT_LE(vol.garment_bary(v, k), 1.0);
    }
    ASSERT_NEAR(vol.garment_bary.row(v).sum(), 1.0, 1e-12);
  }
  const MatX3 decoded = gf::decode_garment(vol, vol.V);
  EXPECT_LT((decoded - g.V).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(TetVolume, BoundaryLoopsOfTubeSphereAndTriangle) {
  const TriMesh t = tube(0.1, 0.4, 16, 5);
  const auto loops = gf::boundary_loops(t.F);
  ASSERT_EQ(loops.size(), 2u);
  for (const auto& loop : loops) {
    ASSERT_EQ(loop.size(), 16u);
    // Consecutive loop vertices are neighbours on one ring.
    const int ring = loop[0] / 16;
    for (size_t i = 0; i < loop.size(); ++i) {
      EXPECT_EQ(loop[i] / 16, ring);
      const int d = std::abs(loop[i] % 16 - loop[(i + 1) % loop.size()] % 16);
      EXPECT_TRUE(d == 1 || d == 15);
    }
  }
  EXPECT_TRUE(gf::boundary_loops(sphere(0.1, 8, 12).F).empty());
  MatX3i tri(1, 3);
  tri << 0, 1, 2;
  const auto one = gf::boundary_loops(tri);
  ASSERT_EQ(one.size(), 1u);
  EXPECT_EQ(one[0], (std::vector<int>{0, 1, 2}));
}

TEST(TetVolume, BoundaryLoopSurvivesAFlippedFace) {
  TriMesh t = tube(0.1, 0.4, 12, 3);
  std::swap(t.F(0, 1), t.F(0, 2));  // one face with inconsistent orientation at the bottom rim
  const auto loops = gf::boundary_loops(t.F);
  ASSERT_EQ(loops.size(), 2u);
  EXPECT_EQ(loops[0].size() + loops[1].size(), 24u);
}

TEST(TetVolume, SphereVolumeMatchesVoxelCount) {
  const double r = 0.25, h = 0.02;
  const TriMesh g = sphere(r, 40, 80);
  const gf::TetVolume vol = gf::build_tet_volume(g, h);
  expect_valid_volume(g, vol);
  // Valid voxels cover the ball plus about half a voxel around it.
  const double expected = 4.0 / 3.0 * kPi * r * r * r / (h * h * h);
  EXPECT_NEAR(vol.valid_voxels, expected, 0.2 * expected);
  EXPECT_GT(vol.valid_voxels, vol.surface_voxels);  // the inside is filled
  EXPECT_EQ(vol.boundary_loop_count, 0);
  int tet;
  gf::Vec4 bary;
  EXPECT_TRUE(vol.locate(Vec3::Zero(), tet, bary));
  // The flood fill leaves the outside out: the grid's corner and a point beyond the surface.
  EXPECT_FALSE(vol.locate(vol.origin + Vec3::Constant(0.5 * h), tet, bary));
  EXPECT_FALSE(vol.locate(Vec3(0.75 * (r + 2 * h), 0.75 * (r + 2 * h), 0), tet, bary));
  EXPECT_FALSE(vol.locate(Vec3(10, 0, 0), tet, bary));
}

TEST(TetVolume, OpenTubeIsCappedAndFilled) {
  const double r = 0.1, h = 0.02;
  const TriMesh g = tube(r, 0.4, 24, 9);
  const gf::TetVolume vol = gf::build_tet_volume(g, h);
  expect_valid_volume(g, vol);
  EXPECT_EQ(vol.boundary_loop_count, 2);
  EXPECT_EQ(vol.cap_triangles, 48);
  // Without caps the fill would leak in through the open ends and empty the tube.
  int tet;
  gf::Vec4 bary;
  for (double y : {-0.15, 0.0, 0.15}) EXPECT_TRUE(vol.locate(Vec3(0, y, 0), tet, bary)) << y;
  const double solid = kPi * r * r * 0.4 / (h * h * h);
  EXPECT_GT(vol.valid_voxels, 0.9 * solid);
  EXPECT_LT(vol.valid_voxels, 1.6 * solid);
  EXPECT_FALSE(vol.locate(Vec3(1.6 * r, 0, 0), tet, bary));  // outside the wall
  EXPECT_FALSE(vol.locate(Vec3(0, 0.28, 0), tet, bary));     // beyond the cap
}

TEST(TetVolume, SeparateSpheresStaySeparate) {
  const double h = 0.02;
  const TriMesh g =
      gf::test::concat(sphere(0.1, 16, 24, Vec3(-0.2, 0, 0)), sphere(0.1, 16, 24, Vec3(0.2, 0, 0)));
  const gf::TetVolume vol = gf::build_tet_volume(g, h);
  expect_valid_volume(g, vol);
  int tet;
  gf::Vec4 bary;
  EXPECT_TRUE(vol.locate(Vec3(-0.2, 0, 0), tet, bary));
  EXPECT_TRUE(vol.locate(Vec3(0.2, 0, 0), tet, bary));
  EXPECT_FALSE(vol.locate(Vec3(0, 0, 0), tet, bary));  // the gap between them is outside
}

TEST(TetVolume, VerticesOnVoxelFacesAndCornersEncodeExactly) {
  // An axis-aligned box whose corners fall on grid planes (the grid starts one voxel below
  // the bounding box), plus a vertex exactly on a voxel edge.
  const double h = 0.05;
  TriMesh g;
  g.V.resize(9, 3);
  g.V << 0, 0, 0, 0.2, 0, 0, 0.2, 0.2, 0, 0, 0.2, 0, 0, 0, 0.2, 0.2, 0, 0.2, 0.2, 0.2, 0.2, 0,
      0.2, 0.2, 0.1, 0.1, 0;
  g.F.resize(13, 3);
  g.F << 0, 2, 1, 0, 3, 8, 8, 3, 2, 4, 5, 6, 4, 6, 7, 0, 1, 5, 0, 5, 4, 1, 2, 6, 1, 6, 5, 2, 3, 7,
      2, 7, 6, 3, 0, 4, 3, 4, 7;
  const gf::TetVolume vol = gf::build_tet_volume(g, h);
  expect_valid_volume(g, vol);
}

TEST(TetVolume, LocateReproducesArbitraryPoints) {
  const TriMesh g = tube(0.1, 0.4, 16, 6);
  const gf::TetVolume vol = gf::build_tet_volume(g, 0.03);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-0.08, 0.08), w(-0.18, 0.18);
  for (int i = 0; i < 200; ++i) {
    const Vec3 p(u(rng), w(rng), u(rng));
    int tet;
    gf::Vec4 bary;
    ASSERT_TRUE(vol.locate(p, tet, bary));
    EXPECT_NEAR(bary.sum(), 1.0, 1e-12);
    EXPECT_GE(bary.minCoeff(), 0.0);
    Vec3 q = Vec3::Zero();
    for (int k = 0; k < 4; ++k) q += bary[k] * vol.V.row(vol.T(tet, k)).transpose();
    EXPECT_LT((q - p).norm(), 1e-12);
  }
}

TEST(TetVolume, DecodeFollowsDeformedNodes) {
  const TriMesh g = tube(0.1, 0.3, 12, 4);
  const gf::TetVolume vol = gf::build_tet_volume(g, 0.04);
  // An affine map of the nodes maps the garment by the same map (Eq. 2 is affine per tet).
  Eigen::Matrix3d a;
  a << 1.1, 0.2, 0, -0.1, 0.9, 0.05, 0, 0.1, 1.2;
  const Vec3 t(0.3, -0.2, 0.1);
  const MatX3 moved = (vol.V * a.transpose()).rowwise() + t.transpose();
  const MatX3 expected = (g.V * a.transpose()).rowwise() + t.transpose();
  EXPECT_LT((gf::decode_garment(vol, moved) - expected).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_THROW(gf::decode_garment(vol, MatX3(3, 3)), gf::Error);
}

TEST(TetVolume, BadInputThrows) {
  const TriMesh g = tube(0.1, 0.3, 8, 3);
  auto status_of = [](auto f) {
    try {
      f();
    } catch (const gf::Error& e) {
      return e.status;
    }
    return gf::Status::ok;
  };
  EXPECT_EQ(status_of([&] { gf::build_tet_volume(TriMesh{}, 0.02); }),
            gf::Status::degenerate_input);
  EXPECT_EQ(status_of([&] { gf::build_tet_volume(g, 1e-4); }), gf::Status::degenerate_input);
  EXPECT_EQ(status_of([&] { gf::build_tet_volume(g, 0.0); }), gf::Status::invalid_argument);
  EXPECT_EQ(status_of([&] { gf::build_tet_volume(g, std::nan("")); }),
            gf::Status::invalid_argument);
  TriMesh bad = g;
  bad.V(0, 0) = std::nan("");
  EXPECT_EQ(status_of([&] { gf::build_tet_volume(bad, 0.02); }), gf::Status::invalid_argument);
  bad = g;
  bad.F(0, 0) = 1000;
  EXPECT_EQ(status_of([&] { gf::build_tet_volume(bad, 0.02); }), gf::Status::invalid_argument);
  EXPECT_EQ(status_of([&] { gf::default_voxel_size(TriMesh{}); }),
            gf::Status::degenerate_input);
}

TEST(TetVolume, DefaultVoxelSizeKeepsTheVolumeModerate) {
  // A torso-sized tube (radius 15 cm, 60 cm tall) with 2 cm edges.
  const TriMesh g = tube(0.15, 0.6, 48, 31);
  const double h = gf::default_voxel_size(g);
  EXPECT_GE(h, 0.01);
  EXPECT_LE(h, 0.03);
  const gf::TetVolume vol = gf::build_tet_volume(g, h);
  EXPECT_GT(vol.V.rows(), 1000);
  EXPECT_LT(vol.V.rows(), 8000);
  // A small garment (a 5 cm cuff) gets a finer grid than a big one.
  const TriMesh cuff = tube(0.025, 0.05, 24, 4);
  EXPECT_LT(gf::default_voxel_size(cuff), h);
}

}  // namespace
