// Default loading regions (paper §5.1) on a procedural mannequin: a torso with a waist, a
// neck, a head, arms in a T pose and legs, each a closed tube, with a simple skeleton.
#include <gtest/gtest.h>

#include <cmath>

#include "loading_regions.h"

namespace {

using gf::MatX3;
using gf::MatX3i;
using gf::Vec3;

// Appends a closed tube along the segment a->b, radius r(s) for s in [0,1] along it.
template <class Radius>
void add_tube(std::vector<Vec3>& V, std::vector<Eigen::Vector3i>& F, const Vec3& a, const Vec3& b,
              Radius radius, int rings, int segments) {
  const Vec3 axis = (b - a).normalized();
  const Vec3 helper = std::abs(axis.y()) < 0.9 ? Vec3::UnitY() : Vec3::UnitX();
  const Vec3 e1 = axis.cross(helper).normalized(), e2 = axis.cross(e1);
  const int base = int(V.size());
  for (int i = 0; i <= rings; ++i) {
    const double s = double(i) / rings;
    for (int j = 0; j < segments; ++j) {
      const double t = 2 * M_PI * j / segments;
      V.push_back(a + s * (b - a) + radius(s) * (std::cos(t) * e1 + std::sin(t) * e2));
    }
  }
  // Side quads, oriented outward (e1 x e2 = axis, counter-clockwise seen from outside).
  for (int i = 0; i < rings; ++i)
    for (int j = 0; j < segments; ++j) {
      const int p = base + i * segments + j, q = base + i * segments + (j + 1) % segments;
      const int p2 = p + segments, q2 = q + segments;
      F.emplace_back(p, q, q2);
      F.emplace_back(p, q2, p2);
    }
  // Caps: a fan around a centre vertex at each end.
  const int c0 = int(V.size());
  V.push_back(a);
  const int c1 = int(V.size());
  V.push_back(b);
  for (int j = 0; j < segments; ++j) {
    const int p = base + j, q = base + (j + 1) % segments;
    F.emplace_back(c0, q, p);
    const int p2 = base + rings * segments + j, q2 = base + rings * segments + (j + 1) % segments;
    F.emplace_back(c1, p2, q2);
  }
}

gf::TriMesh mannequin() {
  std::vector<Vec3> V;
  std::vector<Eigen::Vector3i> F;
  // Torso 0.75..1.42 m, narrowest (the natural waist) at 1.05 m.
  add_tube(V, F, Vec3(0, 0.75, 0), Vec3(0, 1.42, 0),
           [](double s) {
             const double y = 0.75 + 0.67 * s;
             return 0.14 - 0.03 * std::exp(-std::pow((y - 1.05) / 0.08, 2));
           },
           60, 32);
  add_tube(V, F, Vec3(0, 1.40, 0), Vec3(0, 1.52, 0), [](double) { return 0.05; }, 6, 16);
  add_tube(V, F, Vec3(0, 1.50, 0), Vec3(0, 1.72, 0), [](double) { return 0.09; }, 8, 16);
  for (int side = -1; side <= 1; side += 2) {
    add_tube(V, F, Vec3(side * 0.15, 1.35, 0), Vec3(side * 0.75, 1.35, 0),
             [](double) { return 0.045; }, 24, 12);
    add_tube(V, F, Vec3(side * 0.1, 0.82, 0), Vec3(side * 0.1, 0.05, 0),
             [](double) { return 0.07; }, 30, 16);
  }
  gf::TriMesh m;
  m.V.resize(V.size(), 3);
  m.F.resize(F.size(), 3);
  for (size_t i = 0; i < V.size(); ++i) m.V.row(i) = V[i].transpose();
  for (size_t i = 0; i < F.size(); ++i) m.F.row(i) = F[i].transpose();
  return m;
}

struct Joint {
  const char* name;
  int parent;
  Vec3 head, tail;
};

// A simple rig; names given per naming scheme, in the same order.
gf::Skeleton rig(const std::vector<std::string>& names) {
  const std::vector<Joint> joints = {
      {"", -1, {0, 0.88, 0}, {0, 1.05, 0}},        // 0 hips / spine base
      {"", 0, {0, 1.05, 0}, {0, 1.25, 0}},         // 1 spine
      {"", 1, {0, 1.25, 0}, {0, 1.40, 0}},         // 2 chest
      {"", 2, {0, 1.40, 0}, {0, 1.52, 0}},         // 3 neck
      {"", 3, {0, 1.52, 0}, {0, 1.72, 0}},         // 4 head
      {"", 2, {0.02, 1.36, 0}, {0.17, 1.35, 0}},   // 5 clavicle L
      {"", 5, {0.17, 1.35, 0}, {0.45, 1.35, 0}},   // 6 upper arm L
      {"", 6, {0.45, 1.35, 0}, {0.70, 1.35, 0}},   // 7 forearm L
      {"", 2, {-0.02, 1.36, 0}, {-0.17, 1.35, 0}}, // 8 clavicle R
      {"", 8, {-0.17, 1.35, 0}, {-0.45, 1.35, 0}}, // 9 upper arm R
      {"", 9, {-0.45, 1.35, 0}, {-0.70, 1.35, 0}}, // 10 forearm R
      {"", 0, {0.1, 0.86, 0}, {0.1, 0.48, 0}},     // 11 thigh L
      {"", 11, {0.1, 0.48, 0}, {0.1, 0.08, 0}},    // 12 shin L
      {"", 0, {-0.1, 0.86, 0}, {-0.1, 0.48, 0}},   // 13 thigh R
      {"", 13, {-0.1, 0.48, 0}, {-0.1, 0.08, 0}},  // 14 shin R
  };
  gf::Skeleton s;
  s.head.resize(joints.size(), 3);
  s.tail.resize(joints.size(), 3);
  for (size_t i = 0; i < joints.size(); ++i) {
    s.parent.push_back(joints[i].parent);
    s.head.row(i) = joints[i].head.transpose();
    s.tail.row(i) = joints[i].tail.transpose();
  }
  s.names = names;
  return s;
}

const std::vector<std::string> kMakeHuman = {
    "root", "spine04", "spine01", "neck01", "head", "clavicle.L", "upperarm01.L", "lowerarm01.L",
    "clavicle.R", "upperarm01.R", "lowerarm01.R", "upperleg01.L", "lowerleg01.L",
    "upperleg01.R", "lowerleg01.R"};
const std::vector<std::string> kMixamo = {
    "mixamorig:Hips", "mixamorig:Spine", "mixamorig:Spine2", "mixamorig:Neck", "mixamorig:Head",
    "mixamorig:LeftShoulder", "mixamorig:LeftArm", "mixamorig:LeftForeArm",
    "mixamorig:RightShoulder", "mixamorig:RightArm", "mixamorig:RightForeArm",
    "mixamorig:LeftUpLeg", "mixamorig:LeftLeg", "mixamorig:RightUpLeg", "mixamorig:RightLeg"};

// Checks the invariants of the four default regions on the mannequin.
void check_regions(const gf::TriMesh& body, const std::vector<gf::LoadingRegion>& regions) {
  ASSERT_EQ(regions.size(), 4u);
  EXPECT_EQ(regions[0].name, "shoulders");
  EXPECT_EQ(regions[1].name, "upper_back");
  EXPECT_EQ(regions[2].name, "waist");
  EXPECT_EQ(regions[3].name, "hips");
  for (const auto& r : regions) {
    ASSERT_EQ(r.t.size(), body.V.rows()) << r.name;
    EXPECT_GE(r.t.minCoeff(), 0.0) << r.name;
    EXPECT_LE(r.t.maxCoeff(), 1.0) << r.name;
    EXPECT_GT(r.t.maxCoeff(), 0.9) << r.name << ": no centre with t near 1";
    int positive = 0;
    for (int i = 0; i < body.V.rows(); ++i) {
      const Vec3 p = body.V.row(i);
      if (r.t[i] > 0) ++positive;
      const bool arm = std::abs(p.x()) > 0.22 && std::abs(p.y() - 1.35) < 0.06;
      const bool head = p.y() > 1.5;
      const bool lower_leg = p.y() < 0.6;
      EXPECT_FALSE(r.t[i] > 0 && (arm || head || lower_leg))
          << r.name << " reaches " << p.transpose();
    }
    EXPECT_GT(positive, 20) << r.name;
  }
  // The waist band sits at the narrowest section, the hips band just below the hip joints,
  // the shoulders on the top of the torso.
  auto mean_y = [&](const gf::LoadingRegion& r) {
    double sy = 0, st = 0;
    for (int i = 0; i < body.V.rows(); ++i) sy += r.t[i] * body.V(i, 1), st += r.t[i];
    return sy / st;
  };
  EXPECT_NEAR(mean_y(regions[2]), 1.05, 0.02);
  EXPECT_NEAR(mean_y(regions[3]), 0.83, 0.03);
  EXPECT_GT(mean_y(regions[0]), 1.38);
  EXPECT_GT(mean_y(regions[1]), 1.22);
  EXPECT_LT(mean_y(regions[1]), 1.34);
}

TEST(LoadingRegions, MakeHumanNamesGiveFourRegionsOnTheTorso) {
  const gf::TriMesh body = mannequin();
  check_regions(body, gf::default_loading_regions(body, rig(kMakeHuman)));
}

TEST(LoadingRegions, MixamoNamesGiveTheSameRegions) {
  const gf::TriMesh body = mannequin();
  const auto a = gf::default_loading_regions(body, rig(kMakeHuman));
  const auto b = gf::default_loading_regions(body, rig(kMixamo));
  check_regions(body, b);
  for (size_t r = 0; r < a.size(); ++r) EXPECT_LT((a[r].t - b[r].t).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(LoadingRegions, UnnamedSkeletonFallsBackToGeometry) {
  const gf::TriMesh body = mannequin();
  std::vector<std::string> none(15);
  for (size_t i = 0; i < none.size(); ++i) none[i] = "bone" + std::to_string(i);
  const auto a = gf::default_loading_regions(body, rig(kMakeHuman));
  const auto b = gf::default_loading_regions(body, rig(none));
  check_regions(body, b);
  for (size_t r = 0; r < a.size(); ++r) EXPECT_LT((a[r].t - b[r].t).cwiseAbs().maxCoeff(), 1e-9);
  // No names at all: the same.
  const auto c = gf::default_loading_regions(body, rig({}));
  for (size_t r = 0; r < a.size(); ++r) EXPECT_LT((a[r].t - c[r].t).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(LoadingRegions, CoefficientIsSmoothFromCentreToBorder) {
  const gf::TriMesh body = mannequin();
  const auto regions = gf::default_loading_regions(body, rig(kMakeHuman));
  // Waist band on the torso's front line: t rises to 1 at the centre and falls back.
  const auto& waist = regions[2];
  std::vector<std::pair<double, double>> profile;   // (y, t) on the x = 0 front line
  for (int i = 0; i < body.V.rows(); ++i)
    if (std::abs(body.V(i, 0)) < 1e-9 && body.V(i, 2) > 0 && waist.t[i] > 0)
      profile.emplace_back(body.V(i, 1), waist.t[i]);
  std::sort(profile.begin(), profile.end());
  ASSERT_GE(profile.size(), 4u);
  EXPECT_LT(profile.front().second, 0.5);
  EXPECT_LT(profile.back().second, 0.5);
  double peak = 0;
  for (const auto& p : profile) peak = std::max(peak, p.second);
  EXPECT_GT(peak, 0.8);
  const auto& members = waist.vertices;
  EXPECT_GE(members.size(), profile.size());
}

TEST(LoadingRegions, CombineTakesTheMaximum) {
  gf::LoadingRegion a{"a", gf::VecX::Zero(4), {}}, b{"b", gf::VecX::Zero(4), {}};
  a.t << 0.2, 0.0, 1.0, 0.5;
  b.t << 0.1, 0.7, 0.0, 0.6;
  const gf::VecX t = gf::combine_regions({a, b}, 4);
  EXPECT_DOUBLE_EQ(t[0], 0.2);
  EXPECT_DOUBLE_EQ(t[1], 0.7);
  EXPECT_DOUBLE_EQ(t[2], 1.0);
  EXPECT_DOUBLE_EQ(t[3], 0.6);
  EXPECT_THROW(gf::combine_regions({a}, 5), gf::Error);
}

TEST(LoadingRegions, RejectsUnusableSkeletons) {
  const gf::TriMesh body = mannequin();
  gf::Skeleton one;
  one.parent = {-1};
  one.head = MatX3::Zero(1, 3);
  one.tail = MatX3::Zero(1, 3);
  try {
    gf::default_loading_regions(body, one);
    FAIL() << "a one-bone skeleton has no hips, spine or shoulders";
  } catch (const gf::Error& e) {
    EXPECT_EQ(e.status, gf::Status::degenerate_input);
  }
  gf::Skeleton bad = rig(kMakeHuman);
  bad.parent[3] = 7;   // a child before its parent
  EXPECT_THROW(gf::default_loading_regions(body, bad), gf::Error);
  gf::TriMesh empty;
  EXPECT_THROW(gf::default_loading_regions(empty, rig(kMakeHuman)), gf::Error);
}

}  // namespace
