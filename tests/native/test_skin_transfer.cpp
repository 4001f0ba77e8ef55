// Skin weights for the fitted garment: closest-point weights on the skin, blended off it.
#include <gtest/gtest.h>

#include "skin_transfer.h"

namespace {

using gf::MatX3;
using gf::MatX3i;

// A cylinder of radius r along y from y0 to y1 (rings x segments), open at both ends.
gf::TriMesh cylinder(double r, double y0, double y1, int rings, int segments, double x0 = 0) {
  gf::TriMesh m;
  m.V.resize((rings + 1) * segments, 3);
  m.F.resize(2 * rings * segments, 3);
  for (int i = 0; i <= rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const double a = 2 * M_PI * j / segments;
      m.V.row(i * segments + j) << x0 + r * std::cos(a), y0 + (y1 - y0) * i / rings, r * std::sin(a);
    }
  int f = 0;
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const int a = i * segments + j, b = i * segments + (j + 1) % segments;
      m.F.row(f++) << a, b + segments, b;
      m.F.row(f++) << a, a + segments, b + segments;
    }
  return m;
}

// Two-bone weights along y: joint 0 below y = 0.5, joint 1 above, blended over 10 cm.
gf::SkinWeights two_bones(const MatX3& V) {
  gf::SkinWeights w{gf::MatX4i::Zero(V.rows(), 4), gf::MatX4::Zero(V.rows(), 4)};
  for (int i = 0; i < V.rows(); ++i) {
    const double s = std::clamp((V(i, 1) - 0.45) / 0.1, 0.0, 1.0);
    w.joint.row(i) << 0, 1, 0, 0;
    w.weight.row(i) << 1 - s, s, 0, 0;
  }
  return w;
}

TEST(SkinTransfer, ClothOnTheSkinTakesTheSkinsWeights) {
  const gf::TriMesh body = cylinder(0.1, 0, 1, 40, 24);
  const gf::TriangleBvh bvh(body);
  const gf::TriMesh sleeve = cylinder(0.105, 0.1, 0.9, 16, 16);   // 5 mm off the skin
  const gf::SkinWeights w = gf::transfer_skin_weights(sleeve, body, bvh, two_bones(body.V));
  for (int i = 0; i < sleeve.V.rows(); ++i) {
    const double expected = std::clamp((sleeve.V(i, 1) - 0.45) / 0.1, 0.0, 1.0);
    double upper = 0, sum = 0;
    for (int k = 0; k < 4; ++k) {
      EXPECT_GE(w.weight(i, k), 0.0);
      sum += w.weight(i, k);
      if (w.joint(i, k) == 1) upper += w.weight(i, k);
    }
    EXPECT_NEAR(sum, 1.0, 1e-9);
    EXPECT_NEAR(upper, expected, 0.05) << "vertex " << i << " at y " << sleeve.V(i, 1);
  }
}

TEST(SkinTransfer, ClothBetweenTwoLegsBlendsInsteadOfTearing) {
  // Two legs (joints 0 and 1) and a skirt tube around both: its front and back between the legs
  // hang 8 cm from either. Closest-point weights jump from one leg to the other there; the
  // transfer blends them, so that no edge of the skirt goes from one leg to the other at once.
  gf::TriMesh legs = cylinder(0.06, 0, 0.8, 20, 16, -0.09);
  const gf::TriMesh right = cylinder(0.06, 0, 0.8, 20, 16, 0.09);
  const int nl = int(legs.V.rows());
  legs.V.conservativeResize(2 * nl, 3);
  legs.V.bottomRows(nl) = right.V;
  legs.F.conservativeResize(2 * right.F.rows(), 3);
  legs.F.bottomRows(right.F.rows()) = right.F.array() + nl;
  gf::SkinWeights lw{gf::MatX4i::Zero(2 * nl, 4), gf::MatX4::Zero(2 * nl, 4)};
  for (int i = 0; i < 2 * nl; ++i) lw.joint(i, 0) = i < nl ? 0 : 1, lw.weight(i, 0) = 1;
  const gf::TriangleBvh bvh(legs);
  // An elliptic skirt: 16 cm across x, 8 cm deep, touching the outer sides of the legs.
  gf::TriMesh skirt = cylinder(1, 0.3, 0.8, 10, 32);
  for (int i = 0; i < skirt.V.rows(); ++i) skirt.V(i, 0) *= 0.155, skirt.V(i, 2) *= 0.08;
  const gf::SkinWeights w = gf::transfer_skin_weights(skirt, legs, bvh, lw);
  auto right_share = [&](int i) {
    double s = 0;
    for (int k = 0; k < 4; ++k) s += w.joint(i, k) == 1 ? w.weight(i, k) : 0;
    return s;
  };
  double worst_step = 0;
  for (int f = 0; f < skirt.F.rows(); ++f)
    for (int k = 0; k < 3; ++k)
      worst_step = std::max(worst_step, std::abs(right_share(skirt.F(f, k)) - right_share(skirt.F(f, (k + 1) % 3))));
  EXPECT_LT(worst_step, 0.4);   // closest-point weights alone: 1
  // The sides on the legs move with their leg.
  for (int i = 0; i < skirt.V.rows(); ++i) {
    if (skirt.V(i, 0) > 0.15) EXPECT_GT(right_share(i), 0.9);
    if (skirt.V(i, 0) < -0.15) EXPECT_LT(right_share(i), 0.1);
  }
}

class SkinTransferArm : public testing::TestWithParam<double> {};

TEST_P(SkinTransferArm, ClothBetweenAnArmAndTheTorsoMovesWithTheTorso) {
  // A torso (joint 0) with an arm (joint 1) hanging beside it, and a shirt 1 cm off the torso:
  // along the arm the shirt comes within 2 mm of it (closer than to the torso it covers), or,
  // where the arm cuts into the torso as posed bodies do, runs inside the arm.
  gf::TriMesh body = cylinder(0.15, 0, 1, 20, 48);
  const gf::TriMesh arm = cylinder(0.04, 0.1, 0.9, 16, 16, GetParam());
  const int nt = int(body.V.rows());
  body.V.conservativeResize(nt + arm.V.rows(), 3);
  body.V.bottomRows(arm.V.rows()) = arm.V;
  body.F.conservativeResize(body.F.rows() + arm.F.rows(), 3);
  body.F.bottomRows(arm.F.rows()) = arm.F.array() + nt;
  gf::SkinWeights w{gf::MatX4i::Zero(body.V.rows(), 4), gf::MatX4::Zero(body.V.rows(), 4)};
  for (int i = 0; i < body.V.rows(); ++i) w.joint(i, 0) = i < nt ? 0 : 1, w.weight(i, 0) = 1;
  const gf::TriangleBvh bvh(body);
  const gf::TriMesh shirt = cylinder(0.16, 0.2, 0.8, 12, 48);
  const gf::SkinWeights out = gf::transfer_skin_weights(shirt, body, bvh, w);
  for (int i = 0; i < shirt.V.rows(); ++i) {
    double torso = 0;
    for (int k = 0; k < 4; ++k) torso += out.joint(i, k) == 0 ? out.weight(i, k) : 0;
    EXPECT_GT(torso, 0.95) << "vertex " << i << " at " << shirt.V.row(i);
  }
}

INSTANTIATE_TEST_SUITE_P(BesideOrCuttingIn, SkinTransferArm, testing::Values(0.202, 0.18));

TEST(SkinTransfer, BadWeightsAreRefused) {
  const gf::TriMesh body = cylinder(0.1, 0, 1, 4, 8);
  const gf::TriangleBvh bvh(body);
  gf::SkinWeights w = two_bones(body.V);
  w.weight.row(3).setZero();
  EXPECT_THROW(gf::transfer_skin_weights(body, body, bvh, w), gf::Error);
  w = two_bones(body.V);
  w.weight(2, 0) = std::nan("");
  EXPECT_THROW(gf::transfer_skin_weights(body, body, bvh, w), gf::Error);
  w = two_bones(body.V);
  w.joint.conservativeResize(3, 4);
  EXPECT_THROW(gf::transfer_skin_weights(body, body, bvh, w), gf::Error);
}

}  // namespace
