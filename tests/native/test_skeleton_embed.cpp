// Garment skeleton (paper §4.1) on procedural tubes: line-cast embedding of constrained joints,
// the free-joint rule, tails, and the automatic skeleton.
#include <gtest/gtest.h>

#include <cmath>

#include "skeleton_embed.h"
#include "test_meshes.h"

namespace {

using gf::MatX3;
using gf::Skeleton;
using gf::TriMesh;
using gf::Vec3;

const double kPi = 3.14159265358979323846;

// Open cylinder of the given radius around the axis centre + s * axis, s in [-length/2,
// length/2]; axis is +X or +Y.
TriMesh tube(double radius, double length, const Vec3& centre, bool along_x, int segments = 32,
             int rings = 13) {
  TriMesh m;
  m.V.resize(segments * rings, 3);
  for (int r = 0; r < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const double a = 2 * kPi * s / segments;
      const double along = length * (double(r) / (rings - 1) - 0.5);
      const double u = radius * std::cos(a), w = radius * std::sin(a);
      const Vec3 p = along_x ? Vec3(along, u, w) : Vec3(u, along, w);
      m.V.row(r * segments + s) = (centre + p).transpose();
    }
  m.F.resize(2 * segments * (rings - 1), 3);
  int f = 0;
  for (int r = 0; r + 1 < rings; ++r)
    for (int s = 0; s < segments; ++s) {
      const int a = r * segments + s, b = r * segments + (s + 1) % segments;
      m.F.row(f++) << a, a + segments, b;
      m.F.row(f++) << b, a + segments, b + segments;
    }
  return m;
}


// A skeleton from heads and parents; a bone's tail is its first child's head, a leaf's tail
// its head plus leaf_offset.
Skeleton make_skeleton(const std::vector<Vec3>& heads, const std::vector<int>& parents,
                       const Vec3& leaf_offset = Vec3(0.05, 0, 0)) {
  Skeleton s;
  const int n = int(heads.size());
  s.parent = parents;
  s.head.resize(n, 3);
  s.tail.resize(n, 3);
  for (int i = 0; i < n; ++i) s.head.row(i) = heads[size_t(i)].transpose();
  for (int i = 0; i < n; ++i) {
    s.tail.row(i) = (heads[size_t(i)] + leaf_offset).transpose();
    for (int c = n - 1; c > i; --c)
      if (parents[size_t(c)] == i) s.tail.row(i) = heads[size_t(c)].transpose();
  }
  return s;
}

gf::Status status_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const gf::Error& e) {
    return e.status;
  }
  return gf::Status::ok;
}

// A chain along +X from x = -0.2 to 0.5 (8 joints); the tube covers |x| <= 0.325.
struct ChainCase {
  TriMesh garment = tube(0.1, 0.65, Vec3::Zero(), true);
  gf::TriangleBvh bvh{garment};
  Skeleton body, guess;
  ChainCase() {
    std::vector<Vec3> h, g;
    std::vector<int> parents;
    for (int i = 0; i < 8; ++i) {
      const double x = -0.2 + 0.1 * i;
      h.emplace_back(x, 0.0, 0.04 + 0.05 * x);  // S_H: tilted in depth
      g.emplace_back(x, 0.0, 0.04 + 0.05 * x);  // dragged in the view plane only: same depth
      parents.push_back(i - 1);
    }
    body = make_skeleton(h, parents);
    guess = make_skeleton(g, parents);
  }
};

TEST(SkeletonEmbed, ConstrainedJointsMoveOntoTheTubeAxisFromASideView) {
  ChainCase c;
  const gf::Embedding e = gf::embed_skeleton(c.bvh, c.guess, c.body, Vec3(0, 0, -1));
  ASSERT_EQ(e.constrained.size(), 8u);
  for (int i = 0; i < 6; ++i) {
    EXPECT_TRUE(e.constrained[size_t(i)]) << i;
    // The view line hits the wall at z = +-0.1: the joint moves to their mean, the axis.
    EXPECT_NEAR(e.skeleton.head(i, 2), 0.0, 1e-9) << i;
    EXPECT_NEAR(e.skeleton.head(i, 0), c.guess.head(i, 0), 1e-12);
    EXPECT_NEAR(e.skeleton.head(i, 1), c.guess.head(i, 1), 1e-12);
  }
  EXPECT_FALSE(e.constrained[6]);
  EXPECT_FALSE(e.constrained[7]);
}

TEST(SkeletonEmbed, FreeJointsFollowTheRuleFromTwoConstrainedNeighbours) {
  ChainCase c;
  const gf::Embedding e = gf::embed_skeleton(c.bvh, c.guess, c.body, Vec3(0, 0, -1));
  // J_i = s_jk R_jk (J^H_i - J^H_j) + J^G_j with j = joint 5 (x = 0.3) and k = joint 4: R_jk
  // turns the tilted body chain onto the axis, so the free joints continue along the axis
  // (a mere translation would keep the body's depth slope of 5 mm per joint).
  for (int i = 6; i < 8; ++i) {
    const Vec3 hi = c.body.head.row(i), hj = c.body.head.row(5), hk = c.body.head.row(4);
    const Vec3 gj = e.skeleton.head.row(5), gk = e.skeleton.head.row(4);
    const double s = (gk - gj).norm() / (hk - hj).norm();
    const Vec3 expected = gj + s * (hi - hj).norm() * (gj - gk).normalized();
    EXPECT_LT((e.skeleton.head.row(i).transpose() - expected).norm(), 1e-9) << i;
    EXPECT_NEAR(e.skeleton.head(i, 2), 0.0, 1e-9);
  }
  // Tails: a tail at the child's head follows it; the leaf's tail moves with its head by the
  // same map (the body's leaf offset, turned onto the axis and scaled).
  for (int i = 0; i < 7; ++i)
    EXPECT_LT((e.skeleton.tail.row(i) - e.skeleton.head.row(i + 1)).norm(), 1e-12);
  const Vec3 leaf_g = e.skeleton.tail.row(7) - e.skeleton.head.row(7);
  const Vec3 leaf_h = c.body.tail.row(7) - c.body.head.row(7);
  const Vec3 dir_g = e.skeleton.head.row(7) - e.skeleton.head.row(6);
  const Vec3 dir_h = c.body.head.row(7) - c.body.head.row(6);
  EXPECT_NEAR(leaf_g.norm(), dir_g.norm() / dir_h.norm() * leaf_h.norm(), 1e-9);
  EXPECT_NEAR(leaf_g.normalized().dot(dir_g.normalized()),
              leaf_h.normalized().dot(dir_h.normalized()), 1e-9);
  EXPECT_GT(std::abs(leaf_h.normalized().dot(dir_h.normalized()) - 1.0), 1e-4);  // not trivial
}

TEST(SkeletonEmbed, FreeSubtreesFarFromTheGarmentArePlacedAndFinite) {
  // A constrained spine in a vertical tube; an arm of 12 joints and a head chain that no line
  // hits; one joint of the arm has only one placed neighbour at first (all around it free).
  const TriMesh garment = tube(0.12, 0.4, Vec3(0, 1.0, 0), false);
  const gf::TriangleBvh bvh(garment);
  std::vector<Vec3> h;
  std::vector<int> p;
  for (int i = 0; i < 5; ++i) {
    h.emplace_back(0, 0.85 + 0.07 * i, 0.02);
    p.push_back(i - 1);
  }
  for (int i = 0; i < 12; ++i) {  // arm from the top spine joint, out of the tube
    h.emplace_back(0.2 + 0.05 * i, 1.15 - 0.02 * i, 0.0);
    p.push_back(i == 0 ? 4 : int(h.size()) - 2);
  }
  h.emplace_back(0, 1.4, 0.03);  // neck and head above the tube
  p.push_back(4);
  h.emplace_back(0, 1.55, 0.04);
  p.push_back(int(h.size()) - 2);
  const Skeleton body = make_skeleton(h, p);
  Skeleton guess = body;
  for (int i = 0; i < guess.size(); ++i) guess.head(i, 0) += 0.01;  // dragged sideways
  guess.tail.col(0).array() += 0.01;
  const gf::Embedding e = gf::embed_skeleton(bvh, guess, body, Vec3(0, 0, -1));
  ASSERT_TRUE(e.skeleton.head.allFinite());
  ASSERT_TRUE(e.skeleton.tail.allFinite());
  int constrained = 0;
  for (bool b : e.constrained) constrained += b;
  EXPECT_EQ(constrained, 5);
  // The spine sits on the tube axis in depth; bone lengths of the free chains follow the
  // spine's scale (1 here, the spine was only moved in depth, which keeps its vertical bones
  // nearly vertical).
  for (int i = 0; i < 5; ++i) EXPECT_NEAR(e.skeleton.head(i, 2), 0.0, 1e-9);
  for (int i = 6; i < 17; ++i) {
    const double lg = (e.skeleton.head.row(i) - e.skeleton.head.row(p[size_t(i)])).norm();
    const double lh = (body.head.row(i) - body.head.row(p[size_t(i)])).norm();
    EXPECT_NEAR(lg, lh, 1e-9) << i;
  }
}

TEST(SkeletonEmbed, OneConstrainedJointGivesATranslation) {
  const TriMesh garment = tube(0.1, 0.2, Vec3::Zero(), true);
  const gf::TriangleBvh bvh(garment);
  const Skeleton body = make_skeleton({Vec3(0, 0, 0.05), Vec3(0.5, 0.1, 0.07)}, {-1, 0});
  const gf::Embedding e = gf::embed_skeleton(bvh, body, body, Vec3(0, 0, -1));
  EXPECT_TRUE(e.constrained[0]);
  EXPECT_FALSE(e.constrained[1]);
  EXPECT_LT((e.skeleton.head.row(1) - Vec3(0.5, 0.1, 0.02).transpose()).norm(), 1e-9);
}

TEST(SkeletonEmbed, CoincidentHeadsStayTogether) {
  // Two bones starting at one point (like pelvis and spine05 of the MakeHuman rig).
  const TriMesh garment = tube(0.1, 0.65, Vec3::Zero(), true);
  const gf::TriangleBvh bvh(garment);
  const Skeleton body = make_skeleton(
      {Vec3(-0.1, 0, 0.03), Vec3(0, 0, 0.03), Vec3(0, 0, 0.03), Vec3(0.1, 0, 0.03),
       Vec3(0, 0.5, 0.03)},
      {-1, 0, 0, 1, 2});
  const gf::Embedding e = gf::embed_skeleton(bvh, body, body, Vec3(0, 0, -1));
  EXPECT_LT((e.skeleton.head.row(1) - e.skeleton.head.row(2)).norm(), 1e-12);
  EXPECT_LT((e.skeleton.tail.row(0) - e.skeleton.head.row(1)).norm(), 1e-12);
  EXPECT_FALSE(e.constrained[4]);
}

TEST(SkeletonEmbed, NearestLayerAroundTheJointGivesItsDepth) {
  // Two nested tubes, the inner one off-centre in depth: the joint takes the mid-depth of the
  // layer around it, not of all four hits.
  const TriMesh garment = gf::test::concat(tube(0.08, 0.4, Vec3(0, 0, 0.03), true),
                                tube(0.2, 0.4, Vec3::Zero(), true));
  const gf::TriangleBvh bvh(garment);
  const Skeleton body = make_skeleton({Vec3(-0.1, 0, 0.05), Vec3(0.1, 0, 0.05)}, {-1, 0});
  const gf::Embedding e = gf::embed_skeleton(bvh, body, body, Vec3(0, 0, 1));
  EXPECT_NEAR(e.skeleton.head(0, 2), 0.03, 1e-9);
  EXPECT_NEAR(e.skeleton.head(1, 2), 0.03, 1e-9);
}

TEST(SkeletonEmbed, JointOutsideAlongItsLineTakesTheMeanOfAllHits) {
  const TriMesh garment = tube(0.1, 0.65, Vec3::Zero(), true);
  const gf::TriangleBvh bvh(garment);
  // Joint 1 lies in front of the tube (z = 0.3): its line hits the wall at z = +-0.1.
  const Skeleton body = make_skeleton({Vec3(-0.1, 0, 0), Vec3(0.1, 0, 0.3)}, {-1, 0});
  const gf::Embedding paper = gf::embed_skeleton(bvh, body, body, Vec3(0, 0, -1));
  EXPECT_TRUE(paper.constrained[1]);
  EXPECT_NEAR(paper.skeleton.head(1, 2), 0.0, 1e-9);
  gf::EmbedOptions inside_only;
  inside_only.keep_inside_depth = true;
  inside_only.require_inside = true;
  const gf::Embedding kept = gf::embed_skeleton(bvh, body, body, Vec3(0, 0, -1), inside_only);
  EXPECT_FALSE(kept.constrained[1]);  // free: follows joint 0, which keeps its place
  EXPECT_LT((kept.skeleton.head - body.head).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SkeletonEmbed, BadInputThrows) {
  ChainCase c;
  EXPECT_EQ(status_of([&] { gf::embed_skeleton(c.bvh, c.guess, c.body, Vec3::Zero()); }),
            gf::Status::invalid_argument);
  Skeleton far = c.guess;
  far.head.col(1).array() += 5.0;  // every line passes above the tube
  EXPECT_EQ(status_of([&] { gf::embed_skeleton(c.bvh, far, c.body, Vec3(0, 0, -1)); }),
            gf::Status::no_overlap);
  Skeleton short_one = make_skeleton({Vec3::Zero()}, {-1});
  EXPECT_EQ(status_of([&] { gf::embed_skeleton(c.bvh, short_one, c.body, Vec3(0, 0, -1)); }),
            gf::Status::invalid_argument);
  Skeleton bad_parent = c.guess;
  bad_parent.parent[2] = 5;
  EXPECT_EQ(status_of([&] { gf::embed_skeleton(c.bvh, bad_parent, bad_parent, Vec3(0, 0, 1)); }),
            gf::Status::invalid_argument);
  Skeleton nan = c.guess;
  nan.head(3, 1) = std::nan("");
  EXPECT_EQ(status_of([&] { gf::embed_skeleton(c.bvh, nan, c.body, Vec3(0, 0, -1)); }),
            gf::Status::invalid_argument);
  EXPECT_EQ(status_of([&] { gf::auto_garment_skeleton(TriMesh{}, c.bvh, c.body); }),
            gf::Status::degenerate_input);
}

// A torso-like vertical tube and a body skeleton standing on y = 0: legs, a spine inside the
// tube (behind its axis, as real spines are) and a head above it.
struct StandingCase {
  Skeleton body;
  StandingCase() {
    std::vector<Vec3> h;
    std::vector<int> p;
    for (int i = 0; i < 18; ++i) {
      h.emplace_back(0, 0.05 * i, 0.03);
      p.push_back(i - 1);
    }
    for (int i = 0; i < 9; ++i) {
      h.emplace_back(0, 0.9 + 0.05 * i, -0.03);
      p.push_back(int(h.size()) - 2);
    }
    h.emplace_back(0, 1.45, 0.0);
    p.push_back(int(h.size()) - 2);
    body = make_skeleton(h, p, Vec3(0, 0.1, 0));
  }
};

TEST(SkeletonEmbed, AutoSkeletonIsTheIdentityForAGarmentMadeOnTheBody) {
  StandingCase c;
  const TriMesh garment = tube(0.15, 0.5, Vec3(0, 1.1, 0), false);
  const gf::TriangleBvh bvh(garment);
  const gf::Embedding e = gf::auto_garment_skeleton(garment, bvh, c.body);
  int constrained = 0;
  for (bool b : e.constrained) constrained += b;
  EXPECT_GE(constrained, 9);
  // Joints inside keep their depth (the paper's mean of hits would move the spine to z = 0).
  EXPECT_LT((e.skeleton.head - c.body.head).cwiseAbs().maxCoeff(), 1e-12);
  EXPECT_LT((e.skeleton.tail - c.body.tail).cwiseAbs().maxCoeff(), 1e-12);
}

TEST(SkeletonEmbed, AutoSkeletonFollowsAGarmentShiftedSideways) {
  StandingCase c;
  const TriMesh garment = tube(0.15, 0.5, Vec3(0.04, 1.1, 0), false);
  const gf::TriangleBvh bvh(garment);
  const gf::Embedding e = gf::auto_garment_skeleton(garment, bvh, c.body);
  for (int i = 0; i < c.body.size(); ++i) {
    EXPECT_NEAR(e.skeleton.head(i, 0), 0.04, 0.005) << i;
    EXPECT_NEAR(e.skeleton.head(i, 1), c.body.head(i, 1), 0.005) << i;
  }
}

}  // namespace

namespace {

// The upper half of a sphere shell, 1 cm off a sphere of radius r standing on y = 0.
TriMesh cap_for_sphere(double r) {
  const TriMesh s = gf::test::uv_sphere(r + 0.01, 24, 32, Vec3(0, r, 0));
  std::vector<int> keep;
  for (int f = 0; f < s.F.rows(); ++f)
    if (s.V(s.F(f, 0), 1) > r && s.V(s.F(f, 1), 1) > r && s.V(s.F(f, 2), 1) > r) keep.push_back(f);
  TriMesh cap{s.V, gf::MatX3i(int(keep.size()), 3)};
  for (size_t i = 0; i < keep.size(); ++i) cap.F.row(int(i)) = s.F.row(keep[i]);
  return cap;
}

}  // namespace

TEST(AutoSkeleton, FindsTheHeightOfTheBodyAGarmentWasMadeOn) {
  const TriMesh body = gf::test::uv_sphere(0.5, 32, 48, Vec3(0, 0.5, 0));
  const gf::InsideTest inside(body);
  const Vec3 feet(0, 0, 0);
  // Made on this body: its own height, exactly.
  EXPECT_EQ(gf::garment_body_height(cap_for_sphere(0.5), inside, feet), 1.0);
  // Made on a body 80 % and 120 % as tall (and as wide): found within a step.
  EXPECT_NEAR(gf::garment_body_height(cap_for_sphere(0.4), inside, feet), 0.8, 0.011);
  EXPECT_NEAR(gf::garment_body_height(cap_for_sphere(0.6), inside, feet), 1.2, 0.011);
  // Within 4 % it keeps the body's own height (the spread of garments on their own body).
  EXPECT_EQ(gf::garment_body_height(cap_for_sphere(0.49), inside, feet), 1.0);
}
