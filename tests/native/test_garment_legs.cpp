// The legs of the body trousers were made for, from their crotch (garment_legs.h): trousers made
// for long legs, on a short-legged body, give legs long enough that its hips land in the
// trousers' seat, not in their legs.
#include <gtest/gtest.h>

#include <cmath>

#include "garment_legs.h"
#include "garment_skeleton.h"
#include "test_meshes.h"

namespace {

using gf::TriMesh;
using gf::Vec3;

// An open vertical tube of radii (rx, rz) around x = cx, from y0 up to y1.
TriMesh vertical_tube(double cx, double rx, double rz, double y0, double y1) {
  const int around = 32, rings = 24;
  TriMesh m;
  m.V.resize(around * rings, 3);
  for (int r = 0; r < rings; ++r)
    for (int k = 0; k < around; ++k) {
      const double phi = 2 * M_PI * k / around;
      m.V.row(r * around + k) << cx + rx * std::cos(phi), y0 + (y1 - y0) * r / (rings - 1),
          rz * std::sin(phi);
    }
  m.F.resize(2 * around * (rings - 1), 3);
  for (int r = 0, f = 0; r + 1 < rings; ++r)
    for (int k = 0; k < around; ++k) {
      const int i = r * around + k, j = r * around + (k + 1) % around;
      m.F.row(f++) << i, i + around, j;
      m.F.row(f++) << j, i + around, j + around;
    }
  return m;
}

TriMesh ellipsoid(const Vec3& r, const Vec3& c) {
  TriMesh m = gf::test::uv_sphere(1.0, 24, 32);
  for (int i = 0; i < m.V.rows(); ++i)
    m.V.row(i) = (m.V.row(i).transpose().cwiseProduct(r) + c).transpose();
  return m;
}

// Trousers made for legs up to `crotch`: a seat from there to the waist at crotch + 0.2, two
// legs 0.09 either side of the midline from the ankles (5 cm) up into the seat.
TriMesh trousers(double crotch) {
  TriMesh t = vertical_tube(0, 0.17, 0.12, crotch, crotch + 0.2);
  for (const double side : {1.0, -1.0})
    t = gf::test::concat(t, vertical_tube(side * 0.09, 0.075, 0.075, 0.05, crotch + 0.02));
  return t;
}

// A body whose torso starts at `crotch` (its hip joints 5 cm above): legs 0.08 either side of
// the midline from the floor, a torso of 0.6 m, a head.
TriMesh body(double crotch) {
  TriMesh b = ellipsoid({0.16, 0.3, 0.11}, {0, crotch + 0.3, 0});
  for (const double side : {1.0, -1.0})
    b = gf::test::concat(b, ellipsoid({0.065, 0.5 * crotch + 0.03, 0.065}, {side * 0.08, 0.5 * crotch + 0.02, 0}));
  return gf::test::concat(b, ellipsoid({0.15, 0.15, 0.15}, {0, crotch + 0.75, 0}));
}

constexpr double kAnkles = 0.05;     // the bodies' ankle joints
constexpr double kShoulders = 1.35;  // and shoulders

gf::BodyProportions one_scale(double s, double hips_y) {
  gf::BodyProportions p;
  p.legs = p.torso = p.width = s;
  p.hips_y = hips_y;
  return p;
}

TEST(GarmentLegs, TheTrousersCrotchAndLegsAreFound) {
  const TriMesh t = trousers(0.8);
  const gf::Crotch c = gf::find_crotch(gf::TriangleBvh(t), 0.0, 1.0, 0.05);
  ASSERT_TRUE(c.found);
  EXPECT_NEAR(c.y, 0.8, 0.01);
  EXPECT_NEAR(c.half_gap, 0.09, 0.01);
}

TEST(GarmentLegs, ASkirtHasNoCrotch) {
  const TriMesh skirt = vertical_tube(0, 0.25, 0.18, 0.4, 1.0);
  EXPECT_FALSE(gf::find_crotch(gf::TriangleBvh(skirt), 0.0, 1.0, 0.0).found);
  // Nor a top open at the front below its collar (its midline meets only the back there),
  // whose front panels lie close either side of the midline.
  const TriMesh tube = vertical_tube(0, 0.2, 0.12, 0.8, 1.4);
  TriMesh open_top = tube;
  int kept = 0;
  for (int i = 0; i < tube.F.rows(); ++i) {
    const Vec3 c = (tube.V.row(tube.F(i, 0)) + tube.V.row(tube.F(i, 1)) + tube.V.row(tube.F(i, 2))) / 3;
    if (!(c.z() > 0 && std::abs(c.x()) < 0.03 && c.y() < 1.3)) open_top.F.row(kept++) = tube.F.row(i);
  }
  open_top.F.conservativeResize(kept, 3);
  EXPECT_FALSE(gf::find_crotch(gf::TriangleBvh(open_top), 0.0, 1.4, 0.0).found);
  // Nor does a surface the midline never meets.
  EXPECT_FALSE(gf::find_crotch(gf::TriangleBvh(trousers(0.8)), 0.0, 0.5, 0.0).found);
}

TEST(GarmentLegs, AShortLeggedBodyGetsTheTrousersLegs) {
  const double crotch = 0.4, hips = crotch + 0.05;
  const gf::InsideTest inside(body(crotch));
  const TriMesh t = trousers(0.8);
  // The fill fit's widest range (1.3) still puts the hips (0.585 m) in the legs, below the seat.
  const gf::BodyProportions fill = one_scale(1.3, hips);
  ASSERT_LT(fill.apply(Vec3(0, hips, 0)).y(), 0.8);
  const gf::BodyProportions p =
      gf::trouser_legs(t, gf::TriangleBvh(t), inside, 0.0, {hips, kAnkles, kShoulders}, fill);
  // The crotch to the ankles (0.4 - 0.05) spans the trousers' crotch to their hems (0.8 - 0.05).
  EXPECT_NEAR(p.legs, 0.75 / 0.35, 0.05);
  EXPECT_NEAR(p.width, 0.09 / 0.08, 0.05);
  EXPECT_DOUBLE_EQ(p.torso, 1.3);
  // The hips land in the seat, between the crotch and the waist; the ankles at the hems.
  const double hips_y = p.apply(Vec3(0, hips, 0)).y();
  EXPECT_GT(hips_y, 0.8);
  EXPECT_LT(hips_y, 1.0);
  // (Each crotch is found to the scan's 5 mm step; the body's counts twice as much here.)
  EXPECT_NEAR(p.apply(Vec3(0, crotch, 0)).y(), 0.8, 0.02);
  EXPECT_NEAR(p.apply(Vec3(0, kAnkles, 0)).y(), 0.05, 0.01);
}

TEST(GarmentLegs, ShortsTakeTheLegsFromTheCrotchAlone) {
  // Shorts end above the knees: the ankles say nothing, the legs scale about the feet.
  const double crotch = 0.4, hips = crotch + 0.05;
  const gf::InsideTest inside(body(crotch));
  TriMesh shorts = vertical_tube(0, 0.17, 0.12, 0.8, 1.0);
  for (const double side : {1.0, -1.0})
    shorts = gf::test::concat(shorts, vertical_tube(side * 0.09, 0.075, 0.075, 0.6, 0.82));
  const gf::BodyProportions fill = one_scale(1.3, hips);
  const gf::BodyProportions p =
      gf::trouser_legs(shorts, gf::TriangleBvh(shorts), inside, 0.0, {hips, kAnkles, kShoulders}, fill);
  EXPECT_NEAR(p.legs, 2.0, 0.05);
  EXPECT_DOUBLE_EQ(p.feet.y(), 0.0);
  EXPECT_GT(p.apply(Vec3(0, hips, 0)).y(), 0.8);
}

TEST(GarmentLegs, OverallsKeepTheirShouldersWhereTheFillFitPutThem) {
  // A bib (three layers) up to 1.45 m: the garment covers the torso, whose shoulders the fill fit
  // saw; the legs still come from the crotch, the torso spans the new hips to those shoulders.
  const double crotch = 0.4, hips = crotch + 0.05, shoulders = crotch + 0.54;
  const gf::InsideTest inside(body(crotch));
  TriMesh overalls = trousers(0.8);
  for (const double r : {0.17, 0.18, 0.19})
    overalls = gf::test::concat(overalls, vertical_tube(0, r, r - 0.05, 1.0, 1.45));
  const gf::BodyProportions fill = one_scale(1.3, hips);
  const gf::BodyProportions p = gf::trouser_legs(overalls, gf::TriangleBvh(overalls), inside, 0.0,
                                                 {hips, kAnkles, shoulders}, fill);
  EXPECT_NEAR(p.legs, 0.75 / 0.35, 0.05);
  EXPECT_GT(p.apply(Vec3(0, hips, 0)).y(), 0.8);
  EXPECT_NEAR(p.apply(Vec3(0, shoulders, 0)).y(), fill.apply(Vec3(0, shoulders, 0)).y(), 1e-9);
  EXPECT_LT(p.torso, 1.0);
  // Shoulders the new hips would pass (a torso under 0.6): the fill fit is kept.
  const gf::BodyProportions low = gf::trouser_legs(overalls, gf::TriangleBvh(overalls), inside, 0.0,
                                                   {hips, kAnkles, shoulders}, one_scale(1.12, hips));
  EXPECT_DOUBLE_EQ(low.legs, 1.12);
}

TEST(GarmentLegs, TrousersMadeForSuchLegsKeepTheFillFit) {
  const double crotch = 0.78, hips = crotch + 0.05;
  const gf::InsideTest inside(body(crotch));
  const TriMesh t = trousers(0.8);
  const gf::BodyProportions fill = one_scale(1.02, hips);
  const gf::BodyProportions p =
      gf::trouser_legs(t, gf::TriangleBvh(t), inside, 0.0, {hips, kAnkles, kShoulders}, fill);
  EXPECT_DOUBLE_EQ(p.legs, 1.02);
  EXPECT_DOUBLE_EQ(p.width, 1.02);
}

TEST(GarmentLegs, AGarmentWithoutLegsOrAnEmptyOneChangesNothing) {
  const double hips = 0.45;
  const gf::InsideTest inside(body(0.4));
  const TriMesh skirt = vertical_tube(0, 0.25, 0.18, 0.4, 1.0);
  const gf::BodyProportions fill = one_scale(1.1, hips);
  const gf::JointHeights joints{hips, kAnkles, kShoulders};
  EXPECT_DOUBLE_EQ(gf::trouser_legs(skirt, gf::TriangleBvh(skirt), inside, 0.0, joints, fill).legs, 1.1);
  const TriMesh empty;
  EXPECT_DOUBLE_EQ(gf::trouser_legs(empty, gf::TriangleBvh(empty), inside, 0.0, joints, fill).legs, 1.1);
}

// A 15-joint rig (Mixamo-like) standing in body(crotch): hips, spine, neck, head, then per side
// shoulder, elbow, wrist, hip, knee, ankle; arms hanging at 45 degrees.
enum Bone { kHips, kSpine, kNeck, kHead, kShoulderL, kElbowL, kWristL, kShoulderR, kElbowR,
            kWristR, kHipL, kKneeL, kAnkleL, kHipR, kKneeR, kAnkleR, kBones };

gf::Skeleton short_legged_rig(double crotch) {
  gf::Skeleton s;
  s.parent = {-1, 0, 1, 2, 1, 4, 5, 1, 7, 8, 0, 10, 11, 0, 13, 14};
  s.head.resize(kBones, 3);
  s.tail.resize(kBones, 3);
  auto set = [&](int b, const Vec3& p) { s.head.row(b) = p.transpose(); };
  const double hips = crotch + 0.05;
  set(kHips, Vec3(0, hips, 0));
  set(kSpine, Vec3(0, hips + 0.15, 0));
  set(kNeck, Vec3(0, crotch + 0.58, 0));
  set(kHead, Vec3(0, crotch + 0.65, 0));
  for (const double side : {1.0, -1.0}) {
    const int o = side > 0 ? 0 : 3;
    const Vec3 shoulder(side * 0.18, crotch + 0.54, 0), down(side * 0.7071, -0.7071, 0);
    set(kShoulderL + o, shoulder);
    set(kElbowL + o, shoulder + 0.2 * down);
    set(kWristL + o, shoulder + 0.38 * down);
    set(kHipL + o, Vec3(side * 0.08, hips, 0));
    set(kKneeL + o, Vec3(side * 0.08, 0.5 * (hips + kAnkles), 0));
    set(kAnkleL + o, Vec3(side * 0.08, kAnkles, 0));
  }
  for (int b = 0; b < kBones; ++b) {
    s.tail.row(b) = s.head.row(b) + Vec3(0, 0.05, 0).transpose();
    for (int c = kBones - 1; c > b; --c)
      if (s.parent[size_t(c)] == b && c != kShoulderL && c != kShoulderR && c != kHipL && c != kHipR)
        s.tail.row(b) = s.head.row(c);
  }
  for (const int w : {kWristL, kWristR})
    s.tail.row(w) = s.head.row(w) + 0.08 * (s.head.row(w) - s.head.row(w - 1)).normalized();
  for (const int a : {kAnkleL, kAnkleR}) s.tail.row(a) = s.head.row(a) + Vec3(0, -0.04, 0.1).transpose();
  return s;
}

TEST(GarmentLegs, LongTrousersOnAShortLeggedRigPutItsHipsInTheSeat) {
  // Trousers made for legs twice as long: the automatic garment skeleton's hips lie in the
  // seat (crotch 0.8 to waist 1.0), not in the trouser legs, and its ankles at the hems, so
  // the fit compresses the legs along their bones instead of pulling the waist up the torso.
  const double crotch = 0.4;
  const gf::InsideTest inside(body(crotch));
  const TriMesh t = trousers(0.8);
  const gf::TriangleBvh bvh(t);
  const gf::Embedding e = gf::find_garment_skeleton(t, bvh, short_legged_rig(crotch), &inside);
  for (const int hip : {kHipL, kHipR}) {
    EXPECT_GT(e.skeleton.head(hip, 1), 0.8);
    EXPECT_LT(e.skeleton.head(hip, 1), 1.0);
  }
  EXPECT_GT(e.skeleton.head(kHips, 1), 0.8);
  for (const int ankle : {kAnkleL, kAnkleR}) EXPECT_NEAR(e.skeleton.head(ankle, 1), 0.05, 0.03);
  for (const int knee : {kKneeL, kKneeR}) {
    EXPECT_GT(e.skeleton.head(knee, 1), 0.3);
    EXPECT_LT(e.skeleton.head(knee, 1), 0.6);
    EXPECT_GE(e.confidence[size_t(knee)], 0.5);  // inside its trouser leg
  }
}

}  // namespace
