// The garment's own skeleton (garment_skeleton.h) on garments made of tubes around a known
// skeleton: the joints are found again from the garment alone, whatever pose the body's
// skeleton is in, with a low confidence where the garment does not reach.
#include <gtest/gtest.h>

#include <cmath>

#include "garment_skeleton.h"
#include "test_meshes.h"

namespace {

using gf::Skeleton;
using gf::TriMesh;
using gf::Vec3;

const double kPi = 3.14159265358979323846;

// Open tube of the given radius around the segment a -> b, ends a little past both points.
TriMesh tube(const Vec3& a, const Vec3& b, double radius, double past = 0.0) {
  const int segments = 24, rings = 16;
  const Vec3 d = (b - a).normalized();
  const Vec3 start = a - past * d, end = b + past * d;
  const Vec3 helper = std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 u = d.cross(helper).normalized(), w = d.cross(u);
  TriMesh m;
  m.V.resize(segments * rings, 3);
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double phi = 2 * kPi * s / segments;
      const Vec3 c = start + (end - start) * (double(r) / (rings - 1));
      m.V.row(r * segments + s) = (c + radius * (std::cos(phi) * u + std::sin(phi) * w)).transpose();
    }
  m.F.resize(2 * segments * (rings - 1), 3);
  int f = 0;
  for (int r = 0; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int i = r * segments + s, j = r * segments + (s + 1) % segments;
      m.F.row(f++) << i, i + segments, j;
      m.F.row(f++) << j, i + segments, j + segments;
    }
  return m;
}

// Bones of a 15-joint rig (Mixamo-like, no names): hips, spine, neck, head, then per side
// shoulder, elbow, wrist, hip, knee, ankle. Arms hang `arm_down` radians below horizontal,
// the elbows bend forward by `elbow_bend`.
enum Bone { kHips, kSpine, kNeck, kHead, kShoulderL, kElbowL, kWristL, kShoulderR, kElbowR,
            kWristR, kHipL, kKneeL, kAnkleL, kHipR, kKneeR, kAnkleR, kBones };
constexpr double kUpperArm = 0.28, kForearm = 0.25;

Vec3 arm_dir(double side, double down) { return Vec3(side * std::cos(down), -std::sin(down), 0); }

Skeleton rig(double arm_down, double elbow_bend = 0, double leg_spread = 0) {
  Skeleton s;
  s.parent = {-1, 0, 1, 2, 1, 4, 5, 1, 7, 8, 0, 10, 11, 0, 13, 14};
  s.head.resize(kBones, 3);
  s.tail.resize(kBones, 3);
  auto set = [&](int b, const Vec3& p) { s.head.row(b) = p.transpose(); };
  set(kHips, Vec3(0, 0.95, 0));
  set(kSpine, Vec3(0, 1.15, 0));
  set(kNeck, Vec3(0, 1.42, 0));
  set(kHead, Vec3(0, 1.55, 0));
  for (const double side : {1.0, -1.0}) {
    const int o = side > 0 ? 0 : 3;
    const Vec3 shoulder(side * 0.19, 1.38, 0);
    const Vec3 upper = arm_dir(side, arm_down);
    const Vec3 fore = Eigen::AngleAxisd(side * elbow_bend, Vec3::UnitY()) * upper;
    set(kShoulderL + o, shoulder);
    set(kElbowL + o, shoulder + kUpperArm * upper);
    set(kWristL + o, shoulder + kUpperArm * upper + kForearm * fore);
    const Vec3 hip(side * 0.1, 0.9, 0);
    const Vec3 leg(side * std::sin(leg_spread), -std::cos(leg_spread), 0);
    set(kHipL + o, hip);
    set(kKneeL + o, hip + 0.4 * leg);
    set(kAnkleL + o, hip + 0.8 * leg);
  }
  for (int b = 0; b < kBones; ++b) {
    s.tail.row(b) = s.head.row(b) + Vec3(0, 0.05, 0).transpose();
    for (int c = kBones - 1; c > b; --c)
      if (s.parent[size_t(c)] == b && c != kShoulderL && c != kShoulderR && c != kHipL &&
          c != kHipR)
        s.tail.row(b) = s.head.row(c);
  }
  for (const int w : {kWristL, kWristR})
    s.tail.row(w) = s.head.row(w) + 0.08 * (s.head.row(w) - s.head.row(w - 1)).normalized();
  for (const int a : {kAnkleL, kAnkleR}) s.tail.row(a) = s.head.row(a) + Vec3(0, -0.05, 0.1).transpose();
  return s;
}

// A garment of tubes around the rig: a torso, sleeves (to the wrist, or `sleeve` of the
// upper arm's length) and trouser legs to the ankles.
TriMesh garment_on(const Skeleton& s, double sleeve = 1.0, bool trousers = true) {
  TriMesh g = tube(Vec3(0, 0.85, 0), Vec3(0, 1.45, 0), 0.16);
  for (const int o : {0, 3}) {
    const Vec3 shoulder = s.head.row(kShoulderL + o), elbow = s.head.row(kElbowL + o);
    const Vec3 wrist = s.head.row(kWristL + o);
    if (sleeve < 1) {
      g = gf::test::concat(g, tube(shoulder, shoulder + sleeve * (elbow - shoulder), 0.055, 0.04));
    } else {
      g = gf::test::concat(g, tube(shoulder, elbow, 0.055, 0.04));
      g = gf::test::concat(g, tube(elbow, wrist, 0.045, 0.0));
    }
    if (trousers) {
      g = gf::test::concat(g, tube(s.head.row(kHipL + o), s.head.row(kKneeL + o), 0.075, 0.03));
      g = gf::test::concat(g, tube(s.head.row(kKneeL + o), s.head.row(kAnkleL + o), 0.06, 0.0));
    }
  }
  return g;
}

double distance(const Skeleton& a, const Skeleton& b, int bone) {
  return (a.head.row(bone) - b.head.row(bone)).norm();
}

gf::Embedding find(const TriMesh& g, const Skeleton& body) {
  const gf::TriangleBvh bvh(g);
  return gf::find_garment_skeleton(g, bvh, body);
}

// The garment's arms hang at 45 degrees or stretch out level (a T pose); the body's skeleton
// is in an A pose of 30 degrees: the elbows and wrists are found on the sleeves' axes.
class ArmAngle : public ::testing::TestWithParam<double> {};

TEST_P(ArmAngle, ElbowsAndWristsAreFoundOnTheSleeves) {
  const double angle = GetParam() * kPi / 180;
  const Skeleton made_on = rig(angle), body = rig(30 * kPi / 180);
  const gf::Embedding e = find(garment_on(made_on), body);
  for (const int b : {kShoulderL, kElbowL, kWristL, kShoulderR, kElbowR, kWristR})
    EXPECT_LT(distance(e.skeleton, made_on, b), 0.025) << "bone " << b;
  for (const int b : {kHipL, kKneeL, kHipR, kKneeR, kSpine})
    EXPECT_LT(distance(e.skeleton, made_on, b), 0.025) << "bone " << b;
  EXPECT_GE(e.confidence[kElbowL], 0.75);
  EXPECT_GE(e.confidence[kSpine], 0.75);
  EXPECT_LE(e.confidence[kHead], 0.25);  // no cloth around the head
}

INSTANTIATE_TEST_SUITE_P(GarmentSkeleton, ArmAngle, ::testing::Values(45.0, 0.0, 60.0));

TEST(GarmentSkeleton, LegsSpreadAsTheTrousersAre) {
  const Skeleton made_on = rig(45 * kPi / 180, 0, 12 * kPi / 180), body = rig(45 * kPi / 180);
  const gf::Embedding e = find(garment_on(made_on), body);
  for (const int b : {kKneeL, kAnkleL, kKneeR, kAnkleR})
    EXPECT_LT(distance(e.skeleton, made_on, b), 0.025) << "bone " << b;
}

TEST(GarmentSkeleton, BentElbowsAreFollowed) {
  const Skeleton made_on = rig(45 * kPi / 180, 40 * kPi / 180), body = rig(45 * kPi / 180);
  const gf::Embedding e = find(garment_on(made_on), body);
  for (const int b : {kWristL, kWristR})
    EXPECT_LT(distance(e.skeleton, made_on, b), 0.03) << "bone " << b;
}

TEST(GarmentSkeleton, AShortSleeveGivesNoWrist) {
  const Skeleton made_on = rig(45 * kPi / 180), body = rig(20 * kPi / 180);
  const gf::Embedding e = find(garment_on(made_on, 0.6), body);
  for (const int o : {0, 3}) {
    EXPECT_GE(e.confidence[size_t(kShoulderL + o)], 0.75);
    EXPECT_LE(e.confidence[size_t(kWristL + o)], 0.25);
    EXPECT_FALSE(e.constrained[size_t(kWristL + o)]);
    // The upper arm still follows the sleeve, and the forearm the upper arm.
    EXPECT_LT(distance(e.skeleton, made_on, kElbowL + o), 0.03);
  }
}

TEST(GarmentSkeleton, AHatHasNoSkeletonAndSaysWhy) {
  const Skeleton body = rig(45 * kPi / 180);
  const TriMesh hat = tube(Vec3(0, 1.5, 0), Vec3(0, 1.7, 0), 0.1);
  const gf::TriangleBvh bvh(hat);
  try {
    gf::find_garment_skeleton(hat, bvh, body);
    FAIL() << "a hat got a skeleton";
  } catch (const gf::Error& e) {
    EXPECT_EQ(e.status, gf::Status::no_overlap);
    EXPECT_NE(std::string(e.what()).find("torso"), std::string::npos) << e.what();
  }
}

TEST(GarmentSkeleton, BadInputIsRefused) {
  const Skeleton body = rig(0.5);
  const TriMesh g = garment_on(body);
  const gf::TriangleBvh bvh(g);
  EXPECT_THROW(gf::find_garment_skeleton(TriMesh{}, bvh, body), gf::Error);
  EXPECT_THROW(gf::find_garment_skeleton(g, bvh, Skeleton{}), gf::Error);
}

}  // namespace
