// Skeleton-driven volumetric deformation (§4.2) on procedural voxel volumes: tubes around bone
// chains, built here with the same 6-tet (Kuhn) split and grid layout as tet_volume.cpp.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>

#include "skeleton_deform.h"

namespace {

using gf::MatX3;
using gf::Quat;
using gf::Skeleton;
using gf::TetVolume;
using gf::Vec3;
using gf::Vec4;

// Valid voxels are those whose centre passes `inside`; each splits into 6 tets along the
// 0-7 diagonal (corner code: bit 0 = +x, bit 1 = +y, bit 2 = +z), x-fastest voxel order.
TetVolume voxel_volume(const Vec3& origin, double h, const Eigen::Vector3i& dims,
                       const std::function<bool(const Vec3&)>& inside) {
  TetVolume vol;
  vol.origin = origin;
  vol.voxel_size_m = h;
  vol.dims = dims;
  const int nx = dims[0], ny = dims[1], nz = dims[2];
  vol.voxel_first_tet.assign(size_t(nx) * ny * nz, -1);
  std::vector<int> node((nx + 1) * (ny + 1) * (nz + 1), -1);
  std::vector<Vec3> pos;
  std::vector<Eigen::Vector4i> tets;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (!inside(origin + h * Vec3(i + 0.5, j + 0.5, k + 0.5))) continue;
        int corner[8];
        for (int c = 0; c < 8; ++c) {
          const int ci = i + (c & 1), cj = j + ((c >> 1) & 1), ck = k + ((c >> 2) & 1);
          int& id = node[ci + (nx + 1) * (cj + (ny + 1) * ck)];
          if (id < 0) {
            id = int(pos.size());
            pos.push_back(origin + h * Vec3(ci, cj, ck));
          }
          corner[c] = id;
        }
        vol.voxel_first_tet[vol.voxel_index(i, j, k)] = int(tets.size());
        for (const auto& p : perms) {
          const int c1 = 1 << p[0], c2 = c1 | (1 << p[1]);
          Eigen::Vector4i t(corner[0], corner[c1], corner[c2], corner[7]);
          const Vec3 a = pos[t[1]] - pos[t[0]], b = pos[t[2]] - pos[t[0]];
          if (a.dot(b.cross(pos[t[3]] - pos[t[0]])) < 0) std::swap(t[2], t[3]);
          tets.push_back(t);
        }
        ++vol.valid_voxels;
      }
  vol.V.resize(int(pos.size()), 3);
  for (int n = 0; n < int(pos.size()); ++n) vol.V.row(n) = pos[n];
  vol.T.resize(int(tets.size()), 4);
  for (int t = 0; t < int(tets.size()); ++t) vol.T.row(t) = tets[t].transpose();
  return vol;
}

// A solid tube of radius r around the segment a-b, cut flat at a and b.
std::function<bool(const Vec3&)> tube(const Vec3& a, const Vec3& b, double r) {
  return [=](const Vec3& p) {
    const Vec3 d = b - a;
    const double s = (p - a).dot(d) / d.squaredNorm();
    return s >= 0 && s <= 1 && (p - (a + s * d)).norm() <= r;
  };
}

// A chain of bones through the given points (bone i: p[i] -> p[i+1]).
Skeleton chain(const std::vector<Vec3>& p) {
  Skeleton s;
  const int n = int(p.size()) - 1;
  s.head.resize(n, 3);
  s.tail.resize(n, 3);
  for (int i = 0; i < n; ++i) {
    s.parent.push_back(i - 1);
    s.head.row(i) = p[i];
    s.tail.row(i) = p[i + 1];
  }
  return s;
}

double min_tet_volume(const MatX3& V, const gf::MatX4i& T) {
  double m = 1e300;
  for (int t = 0; t < T.rows(); ++t) {
    const Vec3 a = V.row(T(t, 0)), b = V.row(T(t, 1)), c = V.row(T(t, 2)), d = V.row(T(t, 3));
    m = std::min(m, (b - a).dot((c - a).cross(d - a)) / 6.0);
  }
  return m;
}

// Straight tube along +x around a 2-bone chain (0,0,0)-(0.3,0,0)-(0.6,0,0): radius 5 cm (an
// arm), 2 cm voxels, 1.5 cm past both ends.
struct TubeCase {
  TetVolume vol;
  Skeleton skel;
  TubeCase() {
    const double h = 0.02;
    vol = voxel_volume(Vec3(-0.021, -0.09, -0.09), h, Eigen::Vector3i(32, 9, 9),
                       tube(Vec3(-0.015, 0, 0), Vec3(0.615, 0, 0), 0.05));
    skel = chain({Vec3(0, 0, 0), Vec3(0.3, 0, 0), Vec3(0.6, 0, 0)});
  }
};

TEST(SkeletonDeform, OwnVolumeMatchesLocate) {
  // Guards the test volumes against a change of tet_volume.cpp's grid conventions.
  TubeCase c;
  ASSERT_GT(c.vol.T.rows(), 1000);
  EXPECT_GT(min_tet_volume(c.vol.V, c.vol.T), 0);
  const Vec3 p(0.31, 0.013, -0.007);
  int tet;
  Vec4 bary;
  ASSERT_TRUE(c.vol.locate(p, tet, bary));
  Vec3 q = Vec3::Zero();
  for (int k = 0; k < 4; ++k) q += bary[k] * c.vol.V.row(c.vol.T(tet, k)).transpose();
  EXPECT_LT((q - p).norm(), 1e-9);
}

TEST(SkeletonDeform, RestSkeletonReturnsRestPositions) {
  TubeCase c;
  for (auto energy : {gf::AlignEnergy::rotated_edges, gf::AlignEnergy::laplacian_coordinates}) {
    gf::SkeletonDeformer d;
    d.set_energy(energy);
    d.precompute(c.vol, c.skel, 0.02);
    EXPECT_EQ(d.active_bones().size(), 2u);
    EXPECT_GT(d.constraint_count(), 20);
    const MatX3 out = d.deform(c.skel);
    EXPECT_LT((out - c.vol.V).cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(SkeletonDeform, TranslationTranslatesVolumeIncludingDetachedParts) {
  // The tube plus a detached block (no bone inside it): both must follow a translated S_H.
  const auto in_tube = tube(Vec3(-0.015, 0, 0), Vec3(0.615, 0, 0), 0.05);
  const TetVolume vol = voxel_volume(Vec3(-0.021, -0.09, -0.09), 0.02, Eigen::Vector3i(32, 15, 9),
                                     [&](const Vec3& p) {
                                       return in_tube(p) || (p.y() > 0.125 && p.x() > 0.2 &&
                                                             p.x() < 0.4);
                                     });
  const Skeleton skel = chain({Vec3(0, 0, 0), Vec3(0.3, 0, 0), Vec3(0.6, 0, 0)});
  Skeleton moved = skel;
  const Vec3 offset(0.1, -0.25, 0.4);
  moved.head.rowwise() += offset.transpose();
  moved.tail.rowwise() += offset.transpose();
  MatX3 expected = vol.V;
  expected.rowwise() += offset.transpose();
  // The direct solve (laplacian_coordinates) would fail if the block were left unpinned.
  for (auto energy : {gf::AlignEnergy::rotated_edges, gf::AlignEnergy::laplacian_coordinates}) {
    gf::SkeletonDeformer d;
    d.set_energy(energy);
    d.precompute(vol, skel, 0.02);
    EXPECT_LT((d.deform(moved) - expected).cwiseAbs().maxCoeff(), 1e-6);
  }
}

TEST(SkeletonDeform, StraightTubeSegmentsAtTheJointPlane) {
  TubeCase c;
  gf::SkeletonDeformer d;
  d.precompute(c.vol, c.skel, 0.02);
  for (int i = 0; i < c.vol.V.rows(); ++i) {
    const double x = c.vol.V(i, 0);
    if (x < 0.29) {
      EXPECT_EQ(d.vertex_bone()[i], 0);
    } else if (x > 0.31) {
      EXPECT_EQ(d.vertex_bone()[i], 1);
    }
  }
}

TEST(SkeletonDeform, BentSkeletonSegmentsByTheBisectingPlane) {
  // An L-shaped garment skeleton inside a box. Outside the elbow both bones are equally near
  // (their common end point): the plane bisecting the joint angle decides.
  const TetVolume vol = voxel_volume(Vec3(-0.101, -0.101, -0.05), 0.02, Eigen::Vector3i(25, 25, 5),
                                     [](const Vec3&) { return true; });
  const Skeleton skel = chain({Vec3(0, 0, 0), Vec3(0.3, 0, 0), Vec3(0.3, 0.3, 0)});
  gf::SkeletonDeformer d;
  d.precompute(vol, skel, 0.02);
  const Vec3 elbow(0.3, 0, 0), normal = Vec3(1, 1, 0).normalized();
  int checked = 0;
  for (int i = 0; i < vol.V.rows(); ++i) {
    const Vec3 p = vol.V.row(i);
    const double side = (p - elbow).dot(normal);
    if (p.x() < 0.3 || p.y() > 0 || std::abs(side) < 0.005) continue;  // the outer quadrant
    EXPECT_EQ(d.vertex_bone()[i], side > 0 ? 1 : 0) << p.transpose();
    ++checked;
  }
  EXPECT_GT(checked, 50);
}

TEST(SkeletonDeform, BendFollowsTheSkeleton) {
  TubeCase c;
  Skeleton body = chain({Vec3(0, 0, 0), Vec3(0.3, 0, 0), Vec3(0.3, 0.3, 0)});  // 90 deg at elbow
  const Vec3 elbow(0.3, 0, 0);
  const Eigen::Matrix3d R = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitZ()).toRotationMatrix();
  for (auto energy : {gf::AlignEnergy::rotated_edges, gf::AlignEnergy::laplacian_coordinates}) {
    gf::SkeletonDeformer d;
    d.set_energy(energy);
    d.precompute(c.vol, c.skel, 0.02);
    const MatX3 out = d.deform(body);
    if (energy == gf::AlignEnergy::rotated_edges) {
      EXPECT_GT(d.solve_iterations(), 0);
    }
    EXPECT_GT(min_tet_volume(out, c.vol.T), 0) << "inverted tet";

    // Near their far ends both parts move rigidly with their bones. (Rotations blend from the
    // joint to each bone's midpoint, so the half bones next to the elbow bend with it.)
    double err_upper = 0, err_lower = 0;
    for (int i = 0; i < c.vol.V.rows(); ++i) {
      const Vec3 p = c.vol.V.row(i), q = out.row(i);
      if (p.x() < 0.1) err_upper = std::max(err_upper, (q - p).norm());
      if (p.x() > 0.5) err_lower = std::max(err_lower, (q - (elbow + R * (p - elbow))).norm());
    }
    EXPECT_LT(err_upper, 0.008);
    EXPECT_LT(err_lower, 0.008);

    // Edge strain stays small away from the elbow, large only next to it.
    double strain_far = 0, strain_near = 0;
    for (const auto& e : gf::tet_edges(c.vol.T)) {
      const Vec3 a = c.vol.V.row(e[0]), b = c.vol.V.row(e[1]);
      const double l0 = (a - b).norm(), l = (out.row(e[0]) - out.row(e[1])).norm();
      double& strain = std::abs(a.x() - 0.3) > 0.2 && std::abs(b.x() - 0.3) > 0.2 ? strain_far
                                                                                  : strain_near;
      strain = std::max(strain, std::abs(l / l0 - 1));
    }
    EXPECT_LT(strain_far, 0.08);
    EXPECT_GT(strain_near, 0.2);  // the bend happened

    // The far joint (bone tail) lands near its target: decode it from the deformed tets.
    int tet;
    Vec4 bary;
    ASSERT_TRUE(c.vol.locate(Vec3(0.5999, 0, 0), tet, bary));
    Vec3 tip = Vec3::Zero();
    for (int k = 0; k < 4; ++k) tip += bary[k] * out.row(c.vol.T(tet, k)).transpose();
    EXPECT_LT((tip - Vec3(0.3, 0.3, 0)).norm(), 0.005);
  }
}

TEST(SkeletonDeform, RigidityPassesKeepRigidMotionsAndEaseTheBend) {
  TubeCase c;
  // A rigid motion of the whole skeleton stays rigid with refinement passes (about an axis
  // across the bones: their shortest-arc rotations are then the motion's, no twist is lost).
  Skeleton turned = c.skel;
  const Eigen::Matrix3d Rz = Eigen::AngleAxisd(0.7, Vec3(0, 0.6, 0.8)).toRotationMatrix();
  const Vec3 offset(0.05, -0.1, 0.2);
  for (int j = 0; j < turned.size(); ++j) {
    turned.head.row(j) = (Rz * Vec3(c.skel.head.row(j)) + offset).transpose();
    turned.tail.row(j) = (Rz * Vec3(c.skel.tail.row(j)) + offset).transpose();
  }
  gf::SkeletonDeformer d;
  d.set_rigidity_passes(4);
  d.precompute(c.vol, c.skel, 0.02);
  const MatX3 moved = d.deform(turned);
  for (int i = 0; i < c.vol.V.rows(); ++i)
    EXPECT_LT((Vec3(moved.row(i)) - (Rz * Vec3(c.vol.V.row(i)) + offset)).norm(), 1e-4);

  // At a 90 degree elbow the refined frames stretch the tube's edges less than the skeleton's.
  const Skeleton bent = chain({Vec3(0, 0, 0), Vec3(0.3, 0, 0), Vec3(0.3, 0.3, 0)});
  auto worst_strain = [&](int passes) {
    gf::SkeletonDeformer e;
    e.set_rigidity_passes(passes);
    e.precompute(c.vol, c.skel, 0.02);
    const MatX3 out = e.deform(bent);
    EXPECT_GT(min_tet_volume(out, c.vol.T), 0) << "inverted tet with " << passes << " passes";
    double sum = 0;
    int count = 0;
    for (const auto& edge : gf::tet_edges(c.vol.T)) {
      const double l0 = (c.vol.V.row(edge[0]) - c.vol.V.row(edge[1])).norm();
      const double l = (out.row(edge[0]) - out.row(edge[1])).norm();
      sum += std::abs(l / l0 - 1);
      ++count;
    }
    return sum / count;
  };
  EXPECT_LT(worst_strain(4), worst_strain(0));
}

TEST(SkeletonDeform, RigidityPassesStiffenTetsTheyFindInverted) {
  // A tube bent by 150 and 165 degrees at its elbow: the inner side is crushed, and frames fold
  // tets over there. Passes that find tets inverted stiffen their edges: at most half as many
  // stay inverted as with the skeleton's frames alone (without stiffening, 4 passes left 30 and
  // 41 of them).
  TubeCase c;
  for (double degrees : {150.0, 165.0}) {
    const double a = degrees * M_PI / 180;
    const Skeleton bent = chain({Vec3(0, 0, 0), Vec3(0.3, 0, 0), Vec3(0.3 + 0.3 * std::cos(a), 0.3 * std::sin(a), 0)});
    auto inverted = [&](int passes) {
      gf::SkeletonDeformer d;
      d.set_rigidity_passes(passes);
      d.precompute(c.vol, c.skel, 0.02);
      const MatX3 out = d.deform(bent);
      int count = 0;
      for (int t = 0; t < c.vol.T.rows(); ++t) {
        auto volume = [&](const MatX3& X) {
          const Vec3 p0 = X.row(c.vol.T(t, 0)), p1 = X.row(c.vol.T(t, 1));
          const Vec3 p2 = X.row(c.vol.T(t, 2)), p3 = X.row(c.vol.T(t, 3));
          return (p1 - p0).cross(p2 - p0).dot(p3 - p0);
        };
        count += volume(out) * volume(c.vol.V) <= 0;
      }
      return count;
    };
    const int before = inverted(0), after = inverted(4);
    EXPECT_GT(before, 0) << degrees;
    EXPECT_LE(2 * after, before) << degrees;
  }
}

TEST(SkeletonDeform, LongerBodyBoneStretchesAlongIt) {
  TubeCase c;
  const Skeleton body = chain({Vec3(0, 0, 0), Vec3(0.36, 0, 0), Vec3(0.72, 0, 0)});  // +20%
  gf::SkeletonDeformer d;
  d.precompute(c.vol, c.skel, 0.02);
  const MatX3 out = d.deform(body);
  EXPECT_GT(min_tet_volume(out, c.vol.T), 0);
  // Length mapping: every vertex (surface too) lands at 1.2 x along, unchanged across.
  double err = 0;
  for (int i = 0; i < c.vol.V.rows(); ++i) {
    const Vec3 p = c.vol.V.row(i);
    err = std::max(err, (Vec3(out.row(i)) - Vec3(1.2 * p.x(), p.y(), p.z())).norm());
  }
  EXPECT_LT(err, 0.01);
}

TEST(SkeletonDeform, SlerpIsContinuousAcrossJoints) {
  TubeCase c;
  const Skeleton garment =
      chain({Vec3(0, 0, 0), Vec3(0.2, 0, 0), Vec3(0.4, 0, 0), Vec3(0.6, 0, 0)});
  const Skeleton body =
      chain({Vec3(0, 0, 0), Vec3(0.2, 0, 0), Vec3(0.2, 0.2, 0.05), Vec3(0.1, 0.3, 0.15)});
  gf::SkeletonDeformer d;
  d.precompute(c.vol, garment, 0.02);
  const gf::BoneRotations r = d.bone_rotations(body);
  for (int b = 0; b + 1 < 3; ++b) {
    // Exactly one rotation at the joint, and no jump just before and after it.
    EXPECT_LT(r.rotation(b, 1.0).angularDistance(r.rotation(b + 1, 0.0)), 1e-12);
    EXPECT_LT(r.rotation(b, 0.999).angularDistance(r.rotation(b + 1, 0.001)), 0.01);
    EXPECT_NEAR(r.scale(b, 1.0), r.scale(b + 1, 0.0), 1e-12);
  }
  // The midpoint carries the bone's own shortest-arc rotation.
  for (int b = 0; b < 3; ++b) {
    const Vec3 dg = garment.tail.row(b) - garment.head.row(b);
    const Vec3 dh = body.tail.row(b) - body.head.row(b);
    EXPECT_LT((r.rotation(b, 0.5) * dg.normalized() - dh.normalized()).norm(), 1e-9);
  }
  // The rotations differ between bones, so the test above is not vacuous.
  EXPECT_GT(r.rotation(0, 0.5).angularDistance(r.rotation(2, 0.5)), 0.5);
}

TEST(SkeletonDeform, RigRotationsSetTheTwist) {
  // The rig turns the tube's bones by 90 degrees about an axis off their perpendicular, as a
  // seated body turns a splayed thigh. The shortest arc between the bone directions turns about
  // another axis and twists the bones; with the rig's rotation they turn exactly as the rig did.
  TubeCase c;
  const Quat turn(Eigen::AngleAxisd(-M_PI / 2, Vec3(0.15, 0, 1).normalized()));  // 17 deg twist
  Skeleton body = c.skel;
  for (int b = 0; b < 2; ++b) {
    body.head.row(b) = turn * Vec3(c.skel.head.row(b));
    body.tail.row(b) = turn * Vec3(c.skel.tail.row(b));
  }
  gf::SkeletonDeformer d;
  d.precompute(c.vol, c.skel, 0.02);
  EXPECT_GT(d.bone_rotations(body).rotation(0, 0.5).angularDistance(turn), 0.1);  // needs the rig
  body.rotation.assign(2, turn);
  for (int b = 0; b < 2; ++b)
    EXPECT_LT(d.bone_rotations(body).rotation(b, 0.5).angularDistance(turn), 1e-9);

  // A garment skeleton already in the body's pose is not turned at all.
  // (Its rig says it came there from another rest pose.)
  Skeleton same = c.skel;
  same.rotation.assign(2, turn);
  for (int b = 0; b < 2; ++b)
    EXPECT_LT(d.bone_rotations(same).rotation(b, 0.5).angularDistance(Quat::Identity()), 1e-9);

  // A rig that only twists the bones about themselves: nothing but the rig can tell. Cloth
  // follows a small twist, and of a large one (a forearm turned 80 degrees) 20 degrees.
  const Quat about_itself(Eigen::AngleAxisd(0.3, Vec3::UnitX()));
  same.rotation.assign(2, about_itself);
  for (int b = 0; b < 2; ++b)
    EXPECT_LT(d.bone_rotations(same).rotation(b, 0.5).angularDistance(about_itself), 1e-9);
  same.rotation.assign(1, about_itself);
  EXPECT_THROW(d.bone_rotations(same), gf::Error);
  same.rotation.assign(2, Quat(Eigen::AngleAxisd(1.4, Vec3::UnitX())));
  const Quat followed = d.bone_rotations(same).rotation(0, 0.5);
  EXPECT_NEAR(followed.angularDistance(Quat::Identity()), 20 * M_PI / 180, 1e-9);
  EXPECT_GT((followed * Vec3::UnitY()).z(), 0);  // the rig's way round
}

TEST(SkeletonDeform, BonesOutsideTheVolumeAreInactive) {
  TubeCase c;
  // Bones 0, 1: the tube's chain. 2: a "finger" leaving the tube's end. 3: a zero-length bone.
  // 4: a bone far away. 5: a bone that only enters the tube's skin with its head.
  Skeleton s;
  s.parent = {-1, 0, 1, 1, -1, 0};
  s.head.resize(6, 3);
  s.tail.resize(6, 3);
  s.head << 0, 0, 0, 0.3, 0, 0, 0.6, 0, 0, 0.6, 0, 0, 2, 2, 2, 0.3, 0.04, 0;
  s.tail << 0.3, 0, 0, 0.6, 0, 0, 0.7, 0, 0, 0.6, 0, 0, 2.1, 2, 2, 0.3, 0.4, 0;
  gf::SkeletonDeformer d;
  d.precompute(c.vol, s, 0.02);
  EXPECT_EQ(d.active_bones(), (std::vector<int>{0, 1}));
  for (int b : d.vertex_bone()) EXPECT_TRUE(b == 0 || b == 1);

  // Moving the inactive bones anywhere changes nothing.
  Skeleton body = s;
  const MatX3 rest = d.deform(body);
  body.tail.row(2) << 0.6, -0.1, 0.3;
  body.head.row(4) << -1, 0, 0;
  body.tail.row(5) << 0.1, 0.1, 0.4;
  EXPECT_LT((d.deform(body) - rest).cwiseAbs().maxCoeff(), 1e-9);
  EXPECT_LT((rest - c.vol.V).cwiseAbs().maxCoeff(), 1e-6);
}

TEST(SkeletonDeform, RejectsBadInput) {
  TubeCase c;
  gf::SkeletonDeformer d;
  try {
    d.deform(c.skel);
    ADD_FAILURE() << "deform before precompute";
  } catch (const gf::Error& e) {
    EXPECT_EQ(e.status, gf::Status::not_ready);
  }
  try {
    d.precompute(c.vol, chain({Vec3(3, 3, 3), Vec3(3.3, 3, 3)}), 0.02);
    ADD_FAILURE() << "no bone inside";
  } catch (const gf::Error& e) {
    EXPECT_EQ(e.status, gf::Status::no_overlap);
  }
  try {
    d.precompute(TetVolume(), c.skel, 0.02);
    ADD_FAILURE() << "empty volume";
  } catch (const gf::Error& e) {
    EXPECT_EQ(e.status, gf::Status::degenerate_input);
  }
  EXPECT_THROW(d.precompute(c.vol, c.skel, 0.0), gf::Error);
  d.precompute(c.vol, c.skel, 0.02);
  try {
    d.deform(chain({Vec3(0, 0, 0), Vec3(0.3, 0, 0)}));
    ADD_FAILURE() << "skeleton of another size";
  } catch (const gf::Error& e) {
    EXPECT_EQ(e.status, gf::Status::invalid_argument);
  }
  Skeleton nan = c.skel;
  nan.tail(1, 1) = std::nan("");
  EXPECT_THROW(d.deform(nan), gf::Error);
}

}  // namespace
