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

// The body's skeleton: a spine from the hips up, and one bone down the legs.
gf::Skeleton standing_skeleton() {
  gf::Skeleton s;
  s.parent = {-1, 0};
  s.head.resize(2, 3);
  s.tail.resize(2, 3);
  s.head.row(0) = Vec3(0, kHips, 0).transpose();
  s.tail.row(0) = Vec3(0, 1.5, 0).transpose();
  s.head.row(1) = Vec3(0, kHips, 0).transpose();
  s.tail.row(1) = Vec3(0, 0.01, 0).transpose();
  return s;
}

TEST(GarmentProportions, ASeatedGarmentIsMeasuredOnTheBodySeated) {
  // Made on a body 1.1 times as tall, seated: its legs point forwards from the hips.
  const double h = 1.1, margin = 0.015;
  const TriMesh seated = gf::test::concat(
      ellipsoid(Vec3(0.18, 0.3, 0.12) * h + Vec3::Constant(margin), {0, h * (kHips + 0.3), 0}),
      ellipsoid(Vec3(0.16, 0.1, 0.44) * h + Vec3::Constant(margin), {0, h * kHips, h * 0.45}));
  gf::Skeleton sitting = standing_skeleton();
  sitting.tail.row(1) = Vec3(0, kHips, kHips - 0.01).transpose();
  const gf::Skeleton rest = standing_skeleton();
  const gf::SkeletonPose pose(rest, sitting, true);
  const gf::InsideTest inside(body());
  const double posed = gf::fit_body_height(seated, inside, kFeet, kHips, {&rest, &pose});
  EXPECT_NEAR(posed, h, 0.03);
  // Measured standing, the same garment gives another height.
  const double standing = gf::fit_body_height(seated, inside, kFeet, kHips, {});
  EXPECT_GT(std::abs(standing - h), std::abs(posed - h));
}

}  // namespace
