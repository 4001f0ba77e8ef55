// The proportions of the body a garment was made for (garment_proportions.h), on a body of two
// ellipsoids (legs below the hips at y = 0.9, a torso above) and garments that wrap its torso.
#include <gtest/gtest.h>

#include "garment_proportions.h"
#include "test_meshes.h"

namespace {

using gf::TriMesh;
using gf::Vec3;

constexpr double kHips = 0.9;
const Vec3 kFeet(0, 0, 0);

// An ellipsoid: the unit sphere scaled by r about the origin, then moved to c.
TriMesh ellipsoid(const Vec3& r, const Vec3& c) {
  TriMesh m = gf::test::uv_sphere(1.0, 24, 32);
  for (int i = 0; i < m.V.rows(); ++i)
    m.V.row(i) = (m.V.row(i).transpose().cwiseProduct(r) + c).transpose();
  return m;
}

// Legs from the floor to the hips, a torso from the hips to 1.5 m.
TriMesh body() {
  return gf::test::concat(ellipsoid({0.16, 0.44, 0.1}, {0, 0.45, 0}),
                          ellipsoid({0.18, 0.3, 0.12}, {0, kHips + 0.3, 0}));
}

// A top around the torso of a body whose torso is `torso` times as long, 1.5 cm off it
// sideways, from its hips to its neck.
TriMesh top(double torso) {
  return ellipsoid({0.195, 0.3 * torso, 0.135}, {0, kHips + 0.3 * torso, 0});
}

TEST(GarmentProportions, ALongerTorsoIsFoundWhereTheLegsStay) {
  const gf::InsideTest inside(body());
  const gf::BodyProportions p = gf::fit_body_proportions(top(1.15), inside, kFeet, kHips, 1.0);
  EXPECT_NEAR(p.torso, 1.15, 0.03);
  EXPECT_NEAR(p.legs, 1.0, 0.05);
  // The hips stay where the top starts; the top's neck end moves up with the torso.
  EXPECT_NEAR(p.apply(Vec3(0, kHips, 0)).y(), kHips, 0.03);
  EXPECT_NEAR(p.apply(Vec3(0, 1.5, 0)).y(), kHips + 0.6 * 1.15, 0.03);
}

TEST(GarmentProportions, AGarmentMadeOnThisBodyKeepsOneScale) {
  const gf::InsideTest inside(body());
  const gf::BodyProportions p = gf::fit_body_proportions(top(1.0), inside, kFeet, kHips, 1.0);
  EXPECT_DOUBLE_EQ(p.torso, 1.0);
  EXPECT_DOUBLE_EQ(p.legs, 1.0);
}

TEST(GarmentProportions, TrousersKeepTheOneScale) {
  // A garment mostly below the hips (round the legs) is not split: the torso is not seen.
  const gf::InsideTest inside(body());
  const TriMesh trousers = ellipsoid({0.175, 0.46, 0.115}, {0, 0.45, 0});
  const gf::BodyProportions p = gf::fit_body_proportions(trousers, inside, kFeet, kHips, 1.1);
  EXPECT_DOUBLE_EQ(p.torso, 1.1);
  EXPECT_DOUBLE_EQ(p.legs, 1.1);
}

TEST(GarmentProportions, ApplyAndInvertAreInverse) {
  gf::BodyProportions p;
  p.legs = 0.9;
  p.torso = 1.2;
  p.feet = Vec3(0.01, 0, 0.02);
  p.hips_y = kHips;
  for (const Vec3& x : {Vec3(0.1, 0.3, 0.05), Vec3(-0.2, 1.4, -0.1), Vec3(0, kHips, 0)})
    EXPECT_LT((p.invert(p.apply(x)) - x).norm(), 1e-12);
  // Continuous at the hips: the legs end where the torso starts.
  EXPECT_NEAR(p.apply(Vec3(0, kHips - 1e-9, 0)).y(), p.apply(Vec3(0, kHips, 0)).y(), 1e-8);
}

TEST(GarmentProportions, AnEmptyGarmentOrNoHipsChangesNothing) {
  const gf::InsideTest inside(body());
  const gf::BodyProportions empty = gf::fit_body_proportions(TriMesh{}, inside, kFeet, kHips, 1.05);
  EXPECT_DOUBLE_EQ(empty.torso, 1.05);
  EXPECT_DOUBLE_EQ(empty.legs, 1.05);
  const gf::BodyProportions low = gf::fit_body_proportions(top(1.15), inside, kFeet, -0.1, 1.0);
  EXPECT_DOUBLE_EQ(low.torso, 1.0);
}

}  // namespace
