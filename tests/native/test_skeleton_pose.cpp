// The pose of a skeleton found in a garment (skeleton_pose.h), on a leg of two bones turned to
// sit: points go back to rest through their nearest bone, and the pose carries over to the
// same skeleton scaled to another height.
#include <gtest/gtest.h>

#include "skeleton_pose.h"

namespace {

using gf::Skeleton;
using gf::Vec3;

// A spine from the hips up, and a leg: hip (0.1, 0.9, 0) -> knee 0.4 below -> ankle 0.4 below.
Skeleton standing() {
  Skeleton s;
  s.parent = {-1, 0, 1};
  s.head.resize(3, 3);
  s.tail.resize(3, 3);
  s.head.row(0) = Vec3(0, 0.9, 0).transpose();
  s.tail.row(0) = Vec3(0, 1.5, 0).transpose();
  s.head.row(1) = Vec3(0.1, 0.9, 0).transpose();
  s.tail.row(1) = Vec3(0.1, 0.5, 0).transpose();
  s.head.row(2) = s.tail.row(1);
  s.tail.row(2) = Vec3(0.1, 0.1, 0).transpose();
  return s;
}

// Seated: the thigh points forward (+Z), the shin hangs down from the knee.
Skeleton seated() {
  Skeleton s = standing();
  s.tail.row(1) = Vec3(0.1, 0.9, 0.4).transpose();
  s.head.row(2) = s.tail.row(1);
  s.tail.row(2) = Vec3(0.1, 0.5, 0.4).transpose();
  return s;
}

TEST(SkeletonPose, PointsGoBackToRestThroughTheirNearestBone) {
  const gf::SkeletonPose pose(standing(), seated());
  // On the thigh, 0.2 along it and 3 cm to the side: 0.2 down the standing thigh.
  EXPECT_LT((pose.to_rest(Vec3(0.13, 0.9, 0.2)) - Vec3(0.13, 0.7, 0)).norm(), 1e-9);
  // On the shin, 0.3 below the knee and 4 cm in front of it.
  EXPECT_LT((pose.to_rest(Vec3(0.1, 0.6, 0.44)) - Vec3(0.1, 0.2, 0.04)).norm(), 1e-9);
  // On the torso, which did not turn: unchanged.
  EXPECT_LT((pose.to_rest(Vec3(0, 1.2, 0.1)) - Vec3(0, 1.2, 0.1)).norm(), 1e-9);
  // Unposed, every point stays where it is.
  EXPECT_LT((gf::SkeletonPose(standing(), standing()).to_rest(Vec3(0.1, 0.6, 0.44)) - Vec3(0.1, 0.6, 0.44)).norm(), 1e-9);
}

TEST(SkeletonPose, ThePoseCarriesOverToAScaledSkeleton) {
  const gf::SkeletonPose pose(standing(), seated());
  Skeleton tall = standing();
  tall.head *= 1.1;
  tall.tail *= 1.1;
  const gf::SkeletonPose on_tall = pose.on(tall);
  const Skeleton& s = on_tall.posed();
  // The seated skeleton scaled by 1.1 about the origin: the hip 1.1 times as high, the knee
  // 0.44 in front of it, the ankle 0.44 below the knee.
  EXPECT_LT((Vec3(s.head.row(1)) - Vec3(0.11, 0.99, 0)).norm(), 1e-9);
  EXPECT_LT((Vec3(s.head.row(2)) - Vec3(0.11, 0.99, 0.44)).norm(), 1e-9);
  EXPECT_LT((Vec3(s.tail.row(2)) - Vec3(0.11, 0.55, 0.44)).norm(), 1e-9);
  // And points go back to the tall skeleton's rest.
  EXPECT_LT((on_tall.to_rest(Vec3(0.11, 0.99, 0.22)) - Vec3(0.11, 0.77, 0)).norm(), 1e-9);
}

TEST(SkeletonPose, AnEmptySkeletonLeavesPointsWhereTheyAre) {
  const gf::SkeletonPose pose{Skeleton{}, Skeleton{}};
  EXPECT_EQ(pose.to_rest(Vec3(1, 2, 3)), Vec3(1, 2, 3));
}

}  // namespace
