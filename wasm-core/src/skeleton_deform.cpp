#include "skeleton_deform.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "conjugate_gradients.h"

namespace gf {

namespace {

constexpr double kMinBoneLength_m = 1e-6;  // shorter bones are skipped (zero-length bones)
constexpr double kMaxTwist = 20 * M_PI / 180;  // of a rig's twist, the most that cloth follows
constexpr double kJointTolerance_m = 1e-3;  // bone ends closer than this are one joint
constexpr int kMaxSamplesPerBone = 1000;    // caps the work for a tiny sample spacing
constexpr double kMaxStretch = 2.0;         // axial stretch of T_i is clamped to [1/2, 2]
// Constraint weight lambda relative to the mean diagonal of the smoothness matrix: large enough
// that joints land within a few mm of their targets, small enough that the rotated edges, not
// the sparse samples, shape the volume between them.
constexpr double kConstraintWeight = 10.0;
// Near a joint where two active bones meet, the body skeleton has a corner that the garment
// should round, not copy: constraint weights ramp from kJointWeight at such a joint to 1 at
// kJointRamp of the bone's length from it (a sharp corner folds the inside of a bend).
constexpr double kJointWeight = 0.1;
constexpr double kJointRamp = 0.35;
// Components of the volume that hold no constraint (a detached pocket) follow their bones
// rigidly through a weak pull of every vertex; it only fixes their translation.
constexpr double kFreeWeight = 1e-2;
// Conjugate gradients (rotated_edges): relative residual, iteration cap, and the residual
// still accepted when the cap is hit.
constexpr double kSolveTolerance = 1e-6;
// Refinement passes but the last stop earlier: the next pass's frames change the system anyway.
constexpr double kPassTolerance = 1e-3;
// An as-rigid-as-possible pass that leaves a tet inverted multiplies its edges' weight by this.
constexpr double kStiffening = 4.0;
constexpr int kRotationSteps = 6;
constexpr int kMaxIterations = 2000;
constexpr double kAcceptableError = 1e-4;

void check_skeleton(const Skeleton& s, const std::string& what) {
  const int n = s.size();
  if (n == 0) throw Error(Status::invalid_argument, what + " has no bones");
  if (s.head.rows() != n || s.tail.rows() != n)
    throw Error(Status::invalid_argument, what + " has " + std::to_string(n) + " parents but " +
                                              std::to_string(s.head.rows()) + " heads and " +
                                              std::to_string(s.tail.rows()) + " tails");
  if (!s.head.allFinite() || !s.tail.allFinite())
    throw Error(Status::invalid_argument, what + " has a non-finite joint position");
  for (int i = 0; i < n; ++i)
    if (s.parent[i] < -1 || s.parent[i] >= i)
      throw Error(Status::invalid_argument, what + " bone " + std::to_string(i) + " has parent " +
                                                std::to_string(s.parent[i]) +
                                                " (parents must come first)");
}

struct UnionFind {
  std::vector<int> up;
  explicit UnionFind(int n) : up(n) { std::iota(up.begin(), up.end(), 0); }
  int find(int x) {
    while (up[x] != x) x = up[x] = up[up[x]];
    return x;
  }
  void unite(int a, int b) { up[find(a)] = find(b); }
};

// Number of pieces of at most `spacing` that a length splits into, within [at_least, cap].
int piece_count(double length, double spacing, int at_least) {
  return int(std::clamp(std::ceil(length / spacing), double(at_least), double(kMaxSamplesPerBone)));
}

// Parameter in [0,1] of the point of segment ab nearest to p.
double segment_param(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double dd = d.squaredNorm();
  return dd > 0 ? std::clamp((p - a).dot(d) / dd, 0.0, 1.0) : 0.0;
}

// Normalised, sign-aligned weighted quaternion mean (q and -q are the same rotation).
Quat quaternion_mean(const std::vector<Quat>& q, const std::vector<double>& w) {
  Eigen::Vector4d sum = Eigen::Vector4d::Zero();
  for (size_t k = 0; k < q.size(); ++k) {
    const double sign = q[k].coeffs().dot(q[0].coeffs()) < 0 ? -1.0 : 1.0;
    sum += sign * w[k] * q[k].coeffs();
  }
  if (sum.norm() < 1e-12) return q.empty() ? Quat::Identity() : q[0];
  Quat m;
  m.coeffs() = sum.normalized();
  return m;
}

// The rotation closest to A (its polar rotation), by the fixed-point iteration of Müller et
// al. 2016 from q: each step turns q about the torque its columns feel from A's. Started from
// a nearby rotation it converges in a few steps, and it never returns a reflection.
void closest_rotation(const Eigen::Matrix3d& A, Quat& q) {
  for (int step = 0; step < kRotationSteps; ++step) {
    const Eigen::Matrix3d R = q.toRotationMatrix();
    const Vec3 torque = R.col(0).cross(A.col(0)) + R.col(1).cross(A.col(1)) + R.col(2).cross(A.col(2));
    const double scale = std::abs(R.col(0).dot(A.col(0)) + R.col(1).dot(A.col(1)) + R.col(2).dot(A.col(2)));
    const Vec3 omega = torque / (scale + 1e-12);
    const double angle = omega.norm();
    if (angle < 1e-9) break;
    q = (Quat(Eigen::AngleAxisd(angle, omega / angle)) * q).normalized();
  }
}

// Graph Laplacian K = D - Adj of the tet mesh (K_ij = -1 per edge, K_ii = degree), and its
// edges (i < j). Built straight from the tets: the copies of an edge that neighbouring tets
// share merge in setFromTriplets, then the values are reset. Same edges as tet_edges(), without
// its comparison sort, which on 100k tets cost as much as the whole solve.
SparseMat tet_graph_laplacian(const MatX4i& T, int n, std::vector<Eigen::Vector2i>& edges) {
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(size_t(T.rows()) * 12 + n);
  for (int i = 0; i < n; ++i) trip.emplace_back(i, i, 0.0);
  for (int t = 0; t < T.rows(); ++t)
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) {
        trip.emplace_back(T(t, a), T(t, b), -1.0);
        trip.emplace_back(T(t, b), T(t, a), -1.0);
      }
  SparseMat K(n, n);
  K.setFromTriplets(trip.begin(), trip.end());
  edges.clear();
  edges.reserve(size_t(K.nonZeros() - n) / 2);
  for (int j = 0; j < n; ++j) {
    double* diagonal = nullptr;
    int degree = 0;
    for (SparseMat::InnerIterator it(K, j); it; ++it) {
      if (it.row() == j) {
        diagonal = &it.valueRef();
        continue;
      }
      it.valueRef() = -1.0;
      ++degree;
      if (it.row() < j) edges.emplace_back(int(it.row()), j);
    }
    *diagonal = degree;
  }
  return K;
}

}  // namespace

Quat BoneRotations::rotation(int bone, double s) const {
  s = std::clamp(s, 0.0, 1.0);
  return s <= 0.5 ? head[bone].slerp(2 * s, mid[bone]) : mid[bone].slerp(2 * s - 1, tail[bone]);
}

double BoneRotations::scale(int bone, double s) const {
  s = std::clamp(s, 0.0, 1.0);
  return s <= 0.5 ? head_scale[bone] + 2 * s * (mid_scale[bone] - head_scale[bone])
                  : mid_scale[bone] + (2 * s - 1) * (tail_scale[bone] - mid_scale[bone]);
}

void SkeletonDeformer::precompute(const TetVolume& volume, const Skeleton& garment_skeleton,
                                  double sample_spacing_m) {
  check_skeleton(garment_skeleton, "garment skeleton");
  const int n = int(volume.V.rows());
  if (n == 0 || volume.T.rows() == 0)
    throw Error(Status::degenerate_input, "the garment volume has no tetrahedra");
  if (!volume.V.allFinite() || volume.T.minCoeff() < 0 || volume.T.maxCoeff() >= n)
    throw Error(Status::invalid_argument, "the garment volume has bad vertices or tet indices");
  if (!(sample_spacing_m > 0) || !std::isfinite(sample_spacing_m))
    throw Error(Status::invalid_argument, "the bone sample spacing must be a positive length");

  ready_ = false;
  ldlt_.reset();
  const int nb = garment_skeleton.size();
  bone_count_ = nb;
  garment_head_ = garment_skeleton.head;
  garment_tail_ = garment_skeleton.tail;
  rest_ = volume.V;

  find_active_bones(volume, sample_spacing_m);
  find_joints(garment_skeleton);
  segment_volume();
  add_constraints(volume, sample_spacing_m);
  build_system(volume);
  ready_ = true;
}

void SkeletonDeformer::find_active_bones(const TetVolume& volume, double sample_spacing_m) {
  const int nb = bone_count_;
  // Active bones: those the volume surrounds. A bone counts when enough of its length lies
  // inside (half of it, or two sample spacings), measured at the midpoints of pieces a quarter
  // spacing long, so that a hand bone whose wrist end pokes into a cuff stays out of the fit.
  active_.assign(nb, 0);
  inside_length_m_.assign(nb, 0.0);
  active_bones_.clear();
  for (int b = 0; b < nb; ++b) {
    const Vec3 h = garment_head_.row(b), t = garment_tail_.row(b);
    const double len = (t - h).norm();
    if (len < kMinBoneLength_m) continue;
    const int pieces = piece_count(len, 0.25 * sample_spacing_m, 8);
    int inside = 0;
    for (int k = 0; k < pieces; ++k) {
      int tet;
      Vec4 bary;
      if (volume.locate(h + (k + 0.5) / pieces * (t - h), tet, bary)) ++inside;
    }
    inside_length_m_[b] = len * inside / pieces;
    if (inside_length_m_[b] >= std::min(0.5 * len, 2 * sample_spacing_m) - 1e-12) {
      active_[b] = 1;
      active_bones_.push_back(b);
    }
  }
  if (active_bones_.empty())
    throw Error(Status::no_overlap,
                "no bone of the garment skeleton lies inside the garment volume");
}

void SkeletonDeformer::find_joints(const Skeleton& garment_skeleton) {
  const int nb = bone_count_;
  // Joints: bone ends that coincide along the hierarchy (a child's head at its parent's tail,
  // siblings at one head); zero-length bones pass their joint through.
  UnionFind uf(2 * nb);
  for (int b = 0; b < nb; ++b) {
    const Vec3 h = garment_head_.row(b), t = garment_tail_.row(b);
    if ((t - h).norm() < kMinBoneLength_m) uf.unite(2 * b, 2 * b + 1);
    const int p = garment_skeleton.parent[b];
    if (p >= 0) {
      if ((h - garment_tail_.row(p).transpose()).norm() < kJointTolerance_m)
        uf.unite(2 * b, 2 * p + 1);
      else if ((h - garment_head_.row(p).transpose()).norm() < kJointTolerance_m)
        uf.unite(2 * b, 2 * p);
    }
  }
  std::vector<int> roots;
  for (int b = 0; b < nb; ++b)
    if (garment_skeleton.parent[b] < 0) roots.push_back(b);
  for (size_t i = 0; i < roots.size(); ++i)
    for (size_t j = i + 1; j < roots.size(); ++j)
      if ((garment_head_.row(roots[i]) - garment_head_.row(roots[j])).norm() < kJointTolerance_m)
        uf.unite(2 * roots[i], 2 * roots[j]);
  std::vector<int> id(2 * nb, -1);
  end_joint_.assign(2 * nb, -1);
  joint_ends_.clear();
  for (int e = 0; e < 2 * nb; ++e) {
    const int r = uf.find(e);
    if (id[r] < 0) {
      id[r] = int(joint_ends_.size());
      joint_ends_.emplace_back();
    }
    end_joint_[e] = id[r];
    if (active_[e / 2]) joint_ends_[id[r]].push_back(e);
  }
}

Vec3 SkeletonDeformer::end_position(int e) const {
  return e % 2 == 0 ? Vec3(garment_head_.row(e / 2)) : Vec3(garment_tail_.row(e / 2));
}

Vec3 SkeletonDeformer::bone_dir(int b) const {
  return (garment_tail_.row(b) - garment_head_.row(b)).normalized().transpose();
}

void SkeletonDeformer::segment_volume() {
  const int nb = bone_count_;
  const int n = int(rest_.rows());
  // Segmentation: at each end of an active bone, the plane through the joint that bisects the
  // angle to the bone continuing it there (the most opposite one). A vertex goes to the nearest
  // bone whose slab between its two planes holds it, else to the nearest bone.
  struct Slab {
    Vec3 point[2];
    Vec3 normal[2];  // zero: open end
  };
  std::vector<Slab> slab(nb);
  for (int b : active_bones_) {
    for (int side = 0; side < 2; ++side) {
      const int e = 2 * b + side;
      const Vec3 out = side == 0 ? bone_dir(b) : Vec3(-bone_dir(b));
      double best = 2;
      Vec3 partner = Vec3::Zero();
      for (int f : joint_ends_[end_joint_[e]]) {
        if (f / 2 == b) continue;
        const Vec3 o = f % 2 == 0 ? bone_dir(f / 2) : Vec3(-bone_dir(f / 2));
        if (o.dot(out) < best) best = o.dot(out), partner = o;
      }
      slab[b].point[side] = end_position(e);
      const Vec3 nrm = out - partner;
      slab[b].normal[side] = best < 2 && nrm.norm() > 1e-6 ? Vec3(nrm.normalized()) : Vec3::Zero();
    }
  }
  vertex_bone_.assign(n, -1);
  vertex_s_.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    const Vec3 x = rest_.row(i);
    double best_in = 1e300, best_any = 1e300;
    int bone_in = -1, bone_any = -1;
    for (int b : active_bones_) {
      const Vec3 h = garment_head_.row(b), t = garment_tail_.row(b);
      const double dist = (x - (h + segment_param(x, h, t) * (t - h))).squaredNorm();
      if (dist < best_any) best_any = dist, bone_any = b;
      bool in_slab = true;
      for (int side = 0; side < 2; ++side)
        if ((x - slab[b].point[side]).dot(slab[b].normal[side]) < 0) in_slab = false;
      if (in_slab && dist < best_in) best_in = dist, bone_in = b;
    }
    const int b = bone_in >= 0 ? bone_in : bone_any;
    vertex_bone_[i] = b;
    vertex_s_[i] = segment_param(x, garment_head_.row(b), garment_tail_.row(b));
  }
}

void SkeletonDeformer::add_constraints(const TetVolume& volume, double sample_spacing_m) {
  const int n = int(rest_.rows());
  // Constraints (Eq. 2 encodings): every joint of active bones, then samples along each active
  // bone, kept where they lie inside the volume. Targets come by length mapping: the same
  // fraction s along the S_H bone (a joint: the mean over the bone ends meeting there).
  std::vector<Eigen::Triplet<double>> at_trip;
  std::vector<Vec3> rest_points;
  target_begin_.assign(1, 0);
  target_terms_.clear();
  std::vector<double> weights;
  auto add_constraint = [&](const Vec3& p, const std::vector<TargetTerm>& terms, double w) {
    int tet;
    Vec4 bary;
    if (!volume.locate(p, tet, bary)) return;
    const int c = int(rest_points.size());
    weights.push_back(w);
    for (int k = 0; k < 4; ++k)
      if (bary[k] != 0) at_trip.emplace_back(volume.T(tet, k), c, bary[k]);
    rest_points.push_back(p);
    target_terms_.insert(target_terms_.end(), terms.begin(), terms.end());
    target_begin_.push_back(int(target_terms_.size()));
  };
  for (const auto& ends : joint_ends_) {
    if (ends.empty()) continue;
    Vec3 p = Vec3::Zero();
    std::vector<TargetTerm> terms;
    for (int e : ends) {
      p += end_position(e) / double(ends.size());
      terms.push_back({e / 2, double(e % 2), 1.0 / ends.size()});
    }
    add_constraint(p, terms, ends.size() >= 2 ? kJointWeight : 1.0);
  }
  // 1 far from shared joints, kJointWeight at one (smoothstep in between).
  auto sample_weight = [&](int b, double s) {
    double d = 1.0;
    if (joint_ends_[end_joint_[2 * b]].size() >= 2) d = std::min(d, s);
    if (joint_ends_[end_joint_[2 * b + 1]].size() >= 2) d = std::min(d, 1 - s);
    const double x = std::clamp(d / kJointRamp, 0.0, 1.0);
    return kJointWeight + (1 - kJointWeight) * x * x * (3 - 2 * x);
  };
  for (int b : active_bones_) {
    const Vec3 h = garment_head_.row(b), t = garment_tail_.row(b);
    const int pieces = piece_count((t - h).norm(), sample_spacing_m, 1);
    for (int k = 1; k < pieces; ++k) {
      const double s = double(k) / pieces;
      add_constraint(h + s * (t - h), {{b, s, 1.0}}, sample_weight(b, s));
    }
  }
  constraint_count_ = int(rest_points.size());
  constraint_rest_.resize(constraint_count_, 3);
  for (int c = 0; c < constraint_count_; ++c) constraint_rest_.row(c) = rest_points[c];
  if (constraint_count_ == 0)
    throw Error(Status::no_overlap, "no joint or bone sample of the garment skeleton lies inside "
                                    "the garment volume");
  constraint_matrix_t_.resize(n, constraint_count_);
  constraint_matrix_t_.setFromTriplets(at_trip.begin(), at_trip.end());
  constraint_weight_ = Eigen::Map<const VecX>(weights.data(), Eigen::Index(weights.size()));
}

void SkeletonDeformer::build_system(const TetVolume& volume) {
  const int n = int(rest_.rows());
  // Smoothness term: Eq. 4 with the rotations fixed first (Eq. 5), in one of two forms.
  //  - laplacian_coordinates: sum_i |L v'_i - T_i d_i|^2, normal equations with L^T L, a
  //    two-ring stencil (4x the non-zeros of L) that fills badly: only a direct solve works
  //    (its condition number is that of L squared).
  //  - rotated_edges (default): sum over tet edges |(v'_i - v'_j) - T_ij (v_i - v_j)|^2 with
  //    T_ij = (T_i + T_j) / 2: the matrix is the graph Laplacian K = D - Adj itself, well
  //    conditioned enough for Jacobi-preconditioned conjugate gradients started from the
  //    rigidly carried volume, so precompute() factorizes nothing.
  // Measured natively (g++ -O2, busy 2-core machine, CPU ms) on MakeHuman garments:
  //   tet vertices           4.0k   6.0k   8.3k   13.7k
  //   L^T L, LDLT factor      351    849   1843    4950
  //   K, LDLT factor           76      -    339     956
  //   K, CG precompute+solve    -     43     68     114   (75-100 iterations, error 1e-6)
  // Quality on the same fits: rotated_edges gives lower garment strain (t-shirt to arms-up:
  // p95 0.24 vs 0.31) and fewer inverted tets in the seated pose; laplacian_coordinates
  // lands joints closer (0.4 vs 1.2 mm), and is kept for comparison.
  // The tet graph depends on the volume alone: kept for another skeleton (a dragged joint).
  if (graph_tets_.rows() != volume.T.rows() || graph_.rows() != n || graph_tets_ != volume.T) {
    graph_ = tet_graph_laplacian(volume.T, n, edges_);
    UnionFind uf(n);
    for (const auto& e : edges_) uf.unite(e[0], e[1]);
    graph_component_.resize(n);
    for (int i = 0; i < n; ++i) graph_component_[i] = uf.find(i);
    graph_tets_ = volume.T;
    // Edge k at its entries of K, for edge_between().
    edge_at_.assign(size_t(graph_.nonZeros()), -1);
    for (size_t k = 0; k < edges_.size(); ++k) {
      edge_at_[size_t(sparse_entry(graph_, edges_[k][0], edges_[k][1]))] = int(k);
      edge_at_[size_t(sparse_entry(graph_, edges_[k][1], edges_[k][0]))] = int(k);
    }
  }
  SparseMat smooth = graph_;
  if (energy_ == AlignEnergy::laplacian_coordinates) {
    laplacian_ = uniform_laplacian(n, edges_);
    laplacian_coords_ = laplacian_ * rest_;
    smooth = SparseMat(laplacian_.transpose()) * laplacian_;
  } else {
    laplacian_.resize(0, 0);
    laplacian_coords_.resize(0, 3);
  }
  const double mean_diag = smooth.diagonal().mean();
  lambda_ = kConstraintWeight * mean_diag;
  free_lambda_ = kFreeWeight * mean_diag;

  // Components of the tet graph that no constraint touches get the weak rigid pull.
  free_vertices_.clear();
  {
    std::vector<char> held(n, 0);
    for (int k = 0; k < constraint_matrix_t_.outerSize(); ++k)
      for (SparseMat::InnerIterator it(constraint_matrix_t_, k); it; ++it)
        held[graph_component_[int(it.row())]] = 1;
    for (int i = 0; i < n; ++i)
      if (!held[graph_component_[i]]) free_vertices_.push_back(i);
  }

  system_ = smooth + lambda_ * SparseMat(constraint_matrix_t_ * constraint_weight_.asDiagonal() *
                                         SparseMat(constraint_matrix_t_.transpose()));
  if (!free_vertices_.empty()) {
    std::vector<Eigen::Triplet<double>> trip;
    for (int i : free_vertices_) trip.emplace_back(i, i, free_lambda_);
    SparseMat pull(n, n);
    pull.setFromTriplets(trip.begin(), trip.end());
    system_ += pull;
  }
  if (energy_ == AlignEnergy::laplacian_coordinates) {
    ldlt_ = std::make_unique<Eigen::SimplicialLDLT<SparseMat>>(system_);
    if (ldlt_->info() != Eigen::Success) {
      ldlt_.reset();
      throw Error(Status::solver_failed, "the skeleton deformation system could not be factorized");
    }
    system_ = SparseMat();
  } else {
    inverse_diagonal_ = system_.diagonal().cwiseInverse();
  }
}

BoneRotations SkeletonDeformer::bone_rotations(const Skeleton& body_skeleton) const {
  if (!ready_) throw Error(Status::not_ready, "precompute the skeleton deformation first");
  check_skeleton(body_skeleton, "body skeleton");
  if (body_skeleton.size() != bone_count_)
    throw Error(Status::invalid_argument,
                "the body skeleton has " + std::to_string(body_skeleton.size()) +
                    " bones, the garment skeleton " + std::to_string(bone_count_));
  const int nb = bone_count_;
  BoneRotations r;
  r.head.assign(nb, Quat::Identity());
  r.mid = r.tail = r.head;
  r.head_scale.assign(nb, 1.0);
  r.mid_scale = r.tail_scale = r.head_scale;
  // Q_i turns S_G's bone onto S_H's by the shortest arc, which leaves the twist about the bone
  // to chance: 14 degrees on a seated thigh, splayed out and turned about a tilted axis. A rig
  // that says how each bone turned from its rest pose settles it. A garment made at rest turns
  // as the rig did, after the short arc from its bone to the rig's rest bone; one already in the
  // body's pose needs the short arc alone. Which of the two the garment skeleton is nearer, as
  // a whole (a bone that only twists cannot tell), blends them. Cloth is not skin: a sleeve
  // over a forearm turned 80 degrees about itself does not turn with it, so the twist followed
  // is at most kMaxTwist.
  const bool rig = !body_skeleton.rotation.empty();
  if (rig && int(body_skeleton.rotation.size()) != nb)
    throw Error(Status::invalid_argument, "the body skeleton's rotations do not match its bones");
  std::vector<Quat> from_rest(nb, Quat::Identity());
  double to_rest = 0, to_pose = 0;
  const auto angle = [](const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); };
  for (int b : active_bones_) {
    const Vec3 dg = garment_tail_.row(b) - garment_head_.row(b);
    const Vec3 dh = body_skeleton.tail.row(b) - body_skeleton.head.row(b);
    if (dh.norm() > kMinBoneLength_m) {
      r.mid[b] = Quat::FromTwoVectors(dg, dh).normalized();
      if (rig) {
        const Quat& turn = body_skeleton.rotation[b];
        const Vec3 rest = turn.conjugate() * dh;
        from_rest[b] = (turn * Quat::FromTwoVectors(dg, rest)).normalized();
        to_rest += angle(dg, rest);
        to_pose += angle(dg, dh);
      }
    }
    r.mid_scale[b] = std::clamp(dh.norm() / dg.norm(), 1 / kMaxStretch, kMaxStretch);
  }
  if (rig) {
    const double at_rest = to_rest + to_pose > 1e-9 ? to_pose / (to_rest + to_pose) : 1.0;
    for (int b : active_bones_) {
      const double twist = r.mid[b].angularDistance(from_rest[b]);
      const double follow = twist > kMaxTwist ? kMaxTwist / twist : 1.0;
      r.mid[b] = r.mid[b].slerp(at_rest * follow, from_rest[b]).normalized();
    }
  }
  // A joint gets the mean of its adjacent active bones, weighted by how much of each the volume
  // holds: a bone that barely enters does not turn the joint.
  for (const auto& ends : joint_ends_) {
    if (ends.empty()) continue;
    std::vector<Quat> q;
    std::vector<double> w;
    double scale = 0, wsum = 0;
    for (int e : ends) {
      q.push_back(r.mid[e / 2]);
      w.push_back(inside_length_m_[e / 2]);
      scale += w.back() * r.mid_scale[e / 2];
      wsum += w.back();
    }
    const Quat mean = quaternion_mean(q, w);
    scale /= wsum;
    for (int e : ends) {
      (e % 2 == 0 ? r.head : r.tail)[e / 2] = mean;
      (e % 2 == 0 ? r.head_scale : r.tail_scale)[e / 2] = scale;
    }
  }
  return r;
}

int SkeletonDeformer::edge_between(int i, int j) const {
  const int at = sparse_entry(graph_, i, j);
  return at < 0 ? -1 : edge_at_[size_t(at)];
}

MatX3 SkeletonDeformer::deform(const Skeleton& body_skeleton) const {
  const BoneRotations rot = bone_rotations(body_skeleton);
  const int n = int(rest_.rows());

  // T_i (Eq. 5): the rotation at the vertex's nearest point on its bone, times the bone's axial
  // stretch |B^H|/|B^G| (the length mapping of the constraints, applied to the local frames so
  // that rotated edges and mapped samples agree on a longer or shorter bone).
  std::vector<Eigen::Matrix3d> T(n), stretch(n);
  std::vector<Quat> frame(n);
  for (int i = 0; i < n; ++i) {
    const int b = vertex_bone_[i];
    const double s = vertex_s_[i];
    const Vec3 a = (garment_tail_.row(b) - garment_head_.row(b)).normalized().transpose();
    stretch[i] = Eigen::Matrix3d::Identity() + (rot.scale(b, s) - 1) * a * a.transpose();
    frame[i] = rot.rotation(b, s);
    T[i] = frame[i].toRotationMatrix() * stretch[i];
  }

  // Targets p' of the constraints by length mapping.
  auto body_point = [&](int b, double s) -> Vec3 {
    return body_skeleton.head.row(b) + s * (body_skeleton.tail.row(b) - body_skeleton.head.row(b));
  };
  MatX3 targets(constraint_count_, 3);
  for (int c = 0; c < constraint_count_; ++c) {
    Vec3 p = Vec3::Zero();
    for (int k = target_begin_[c]; k < target_begin_[c + 1]; ++k)
      p += target_terms_[k].weight * body_point(target_terms_[k].bone, target_terms_[k].s);
    targets.row(c) = p;
  }

  // Each vertex carried rigidly by its bone: the pull target of detached components and the
  // starting point of the iterative solve (exact where the skeleton moves rigidly).
  MatX3 rigid(n, 3);
  for (int i = 0; i < n; ++i) {
    const int b = vertex_bone_[i];
    const double s = vertex_s_[i];
    const Vec3 on_bone = garment_head_.row(b) + s * (garment_tail_.row(b) - garment_head_.row(b));
    rigid.row(i) = body_point(b, s) + T[i] * (Vec3(rest_.row(i)) - on_bone);
  }
  // Right-hand side: the constraints' pulls, plus the frames' term (T changes, pulls do not).
  MatX3 pulls = lambda_ * (constraint_matrix_t_ * (constraint_weight_.asDiagonal() * targets));
  for (int i : free_vertices_) pulls.row(i) += free_lambda_ * rigid.row(i);

  MatX3 x;
  if (ldlt_) {
    MatX3 delta(n, 3);
    for (int i = 0; i < n; ++i)
      delta.row(i) = (T[i] * laplacian_coords_.row(i).transpose()).transpose();
    x = MatX3(ldlt_->solve(Eigen::MatrixXd(pulls + laplacian_.transpose() * delta)));
    last_iterations_ = 0;
  } else {
    // Edge weights: 1, raised on the edges of tets that a pass left inverted.
    std::vector<double> weight;
    SparseMat stiffened;
    VecX stiffened_inverse_diagonal;
    auto rotated_edges = [&] {
      MatX3 r = MatX3::Zero(n, 3);
      for (size_t k = 0; k < edges_.size(); ++k) {
        const auto& e = edges_[k];
        const Vec3 rest_edge = rest_.row(e[0]) - rest_.row(e[1]);
        const Vec3 d = (weight.empty() ? 0.5 : 0.5 * weight[k]) * (T[e[0]] + T[e[1]]) * rest_edge;
        r.row(e[0]) += d.transpose();
        r.row(e[1]) -= d.transpose();
      }
      return r;
    };
    last_iterations_ = 0;
    auto solve = [&](double tolerance) {
      double error = 0;
      last_iterations_ += conjugate_gradients(weight.empty() ? system_ : stiffened,
                                              weight.empty() ? inverse_diagonal_ : stiffened_inverse_diagonal,
                                              pulls + rotated_edges(), x, &error, tolerance, kMaxIterations);
      // Not converged within the cap: still a usable alignment if the residual is small.
      if (!(error <= std::max(tolerance, kAcceptableError)))
        throw Error(Status::solver_failed, "the skeleton deformation solve did not converge");
    };
    x = rigid;
    solve(rigidity_passes_ > 0 ? kPassTolerance : kSolveTolerance);
    // As-rigid-as-possible refinement: each vertex's frame becomes the rotation that best
    // maps its rest edges (stretched by its bone) onto the solved ones, and the same system is
    // solved again from there. Where two bones bend the volume against itself (the front of a
    // hip in a seated pose) the skeleton's frames disagree and fold tets over; frames fitted
    // to the solved shape unfold them, while far from joints they stay the bone's rotation.
    // Where a crease crushes the volume (inside a sharp bend) even those fold some over: the
    // edges of the tets a pass finds inverted weigh kStiffening times more from the next pass
    // on, so that the volume there keeps its shape against the bones' pull.
    auto stiffen_inverted = [&] {
      const std::vector<int> inverted = inverted_tets(graph_tets_, x);
      if (inverted.empty()) return;
      if (weight.empty()) weight.assign(edges_.size(), 1.0);
      std::vector<char> raised(edges_.size(), 0);
      for (int t : inverted)
        for (int a = 0; a < 4; ++a)
          for (int b = a + 1; b < 4; ++b) {
            const int k = edge_between(graph_tets_(t, a), graph_tets_(t, b));
            if (k >= 0) raised[size_t(k)] = 1;
          }
      std::vector<Eigen::Triplet<double>> trip;
      for (size_t k = 0; k < edges_.size(); ++k) {
        if (raised[k]) weight[k] *= kStiffening;
        if (weight[k] == 1.0) continue;
        const double extra = weight[k] - 1.0;
        const int i = edges_[k][0], j = edges_[k][1];
        trip.emplace_back(i, i, extra);
        trip.emplace_back(j, j, extra);
        trip.emplace_back(i, j, -extra);
        trip.emplace_back(j, i, -extra);
      }
      SparseMat add(n, n);
      add.setFromTriplets(trip.begin(), trip.end());
      stiffened = system_ + add;
      stiffened_inverse_diagonal = stiffened.diagonal().cwiseInverse();
    };
    for (int pass = 0; pass < rigidity_passes_; ++pass) {
      stiffen_inverted();
      std::vector<Eigen::Matrix3d> cov(n, Eigen::Matrix3d::Zero());
      for (const auto& e : edges_) {
        const Vec3 now = x.row(e[0]) - x.row(e[1]);
        const Vec3 rest_edge = rest_.row(e[0]) - rest_.row(e[1]);
        cov[e[0]] += now * (stretch[e[0]] * rest_edge).transpose();
        cov[e[1]] += now * (stretch[e[1]] * rest_edge).transpose();
      }
      for (int i = 0; i < n; ++i) {
        closest_rotation(cov[i], frame[i]);
        T[i] = frame[i].toRotationMatrix() * stretch[i];
      }
      solve(pass + 1 == rigidity_passes_ ? kSolveTolerance : kPassTolerance);
    }
  }
  if (!x.allFinite()) throw Error(Status::solver_failed, "the skeleton deformation solve failed");
  return x;
}

}  // namespace gf
