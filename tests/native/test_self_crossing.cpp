// self_crossings(): edges of a mesh through its own triangles.
#include <gtest/gtest.h>

#include <algorithm>
#include <tuple>

#include "self_crossing.h"

namespace {

using gf::Vec3;

// Two squares (two triangles each) in the planes z = 0 and x = 0.5, the second moved by `dx`
// along x and `dz` along z: with dx = 0 it cuts through the first.
gf::TriMesh two_squares(double dx, double dz) {
  gf::TriMesh m;
  m.V.resize(8, 3);
  m.V << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0,
      0.5 + dx, 0.2, -0.5 + dz, 0.5 + dx, 0.8, -0.5 + dz, 0.5 + dx, 0.8, 0.5 + dz, 0.5 + dx, 0.2, 0.5 + dz;
  m.F.resize(4, 3);
  m.F << 0, 1, 2, 0, 2, 3, 4, 5, 6, 4, 6, 7;
  return m;
}

TEST(SelfCrossing, FindsEdgesThroughAnotherPartOnly) {
  const auto crossing = gf::self_crossings(gf::TriangleBvh(two_squares(0, 0)));
  ASSERT_FALSE(crossing.empty());
  for (const auto& c : crossing) {
    // An edge of one square through a triangle of the other, strictly inside the edge.
    EXPECT_EQ(c.a < 4, c.triangle >= 2);
    EXPECT_GT(c.t, 0);
    EXPECT_LT(c.t, 1);
  }
  // Each (edge, triangle) once, in order.
  for (size_t i = 1; i < crossing.size(); ++i)
    EXPECT_TRUE(std::tie(crossing[i - 1].a, crossing[i - 1].b, crossing[i - 1].triangle) <
                std::tie(crossing[i].a, crossing[i].b, crossing[i].triangle));
  EXPECT_TRUE(gf::self_crossings(gf::TriangleBvh(two_squares(0.7, 0))).empty());   // beside it
  EXPECT_TRUE(gf::self_crossings(gf::TriangleBvh(two_squares(0, 0.6))).empty());   // above it
}

TEST(SelfCrossing, MovedFlagsKeepThePairsWithAFlaggedTriangle) {
  const gf::TriangleBvh bvh(two_squares(0, 0));
  std::vector<std::pair<int, int>> all, some;
  bvh.overlapping_pairs(all);
  const char only_last[4] = {0, 0, 0, 1};
  bvh.overlapping_pairs(some, only_last);
  ASSERT_FALSE(some.empty());
  EXPECT_LT(some.size(), all.size());
  for (const auto& [i, j] : some) EXPECT_TRUE(i == 3 || j == 3);
  for (const auto& [i, j] : all)
    if (i == 3 || j == 3) EXPECT_NE(std::find(some.begin(), some.end(), std::make_pair(i, j)), some.end());
  // Triangles sharing a vertex are never candidates.
  for (const auto& [i, j] : all) EXPECT_FALSE((i < 2) == (j < 2));
}

TEST(SelfCrossing, SegmentTriangleIsStrict) {
  const Vec3 a(0, 0, 0), b(1, 0, 0), c(0, 1, 0);
  double t;
  EXPECT_TRUE(gf::segment_crosses_triangle(Vec3(0.2, 0.2, -1), Vec3(0.2, 0.2, 1), a, b, c, t));
  EXPECT_DOUBLE_EQ(t, 0.5);
  EXPECT_FALSE(gf::segment_crosses_triangle(Vec3(0.2, 0.2, 0.1), Vec3(0.2, 0.2, 1), a, b, c, t));   // short
  EXPECT_FALSE(gf::segment_crosses_triangle(Vec3(0.8, 0.8, -1), Vec3(0.8, 0.8, 1), a, b, c, t));    // beside
  EXPECT_FALSE(gf::segment_crosses_triangle(Vec3(0, 0, 0), Vec3(1, 1, 0), a, b, c, t));             // in plane
}

}  // namespace
