#include "drape.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <set>
#include <tuple>

#include <Eigen/Eigenvalues>

#include "laplacian.h"
#include "mesh_geometry.h"
#include "self_crossing.h"

namespace gf {

namespace {

// After the fall, the cloth only creeps when no vertex is faster than this many times the rest
// speed.
constexpr double kCreepFactor = 5;

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Singular values of a triangle's deformation gradient are projected into this range: cloth
// resists stretch strongly, and gives a little under compression (it gathers rather than
// crumpling into folds finer than the mesh).
constexpr double kMinStretch = 1.0;
constexpr double kMaxStretch = 1.0;
constexpr int kGuardRounds = 12;
constexpr double kClearanceQuery_m = 0.04;   // reach of a clearance query

// Where a 3x2 deformation gradient F is projected (its singular values clamped), F^T returned.
Eigen::Matrix<double, 2, 3> project_stretch(const Eigen::Matrix<double, 2, 3>& Ft) {
  const Eigen::Matrix2d C = Ft * Ft.transpose();   // F^T F
  const double det = C.determinant(), trace = C.trace();
  if (kMinStretch == 1 && kMaxStretch == 1 && det > 1e-12 * trace * trace) {
    // Every singular value to 1: the nearest isometry, F (F^T F)^-1/2, in closed form (the
    // square root of a 2x2 SPD matrix is (C + sqrt(det) I) / sqrt(trace + 2 sqrt(det))),
    // without the eigen decomposition (a third of the local step's time).
    const double sd = std::sqrt(det);
    const Eigen::Matrix2d root = (C + sd * Eigen::Matrix2d::Identity()) / std::sqrt(trace + 2 * sd);
    return root.inverse() * Ft;   // (F (C^-1/2))^T = C^-1/2 F^T (C symmetric)
  }
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es;
  es.computeDirect(C);
  const Eigen::Vector2d lam = es.eigenvalues().cwiseMax(0.0);
  const Eigen::Matrix2d V = es.eigenvectors();
  const Eigen::Matrix<double, 3, 2> F = Ft.transpose();
  Eigen::Matrix<double, 3, 2> U;
  const double s1 = std::sqrt(lam[1]), s0 = std::sqrt(lam[0]);
  if (!(s1 > 1e-9)) return Ft;   // collapsed to a point: no direction to restore
  U.col(1) = F * V.col(1) / s1;
  if (s0 > 1e-6 * s1) {
    U.col(0) = F * V.col(0) / s0;
  } else {
    // Collapsed to a segment: any unit vector orthogonal to the first.
    Vec3 a = U.col(1);
    Vec3 o = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    U.col(0) = (o - o.dot(a) * a).normalized();
  }
  const Eigen::Vector2d s(std::clamp(s0, kMinStretch, kMaxStretch),
                          std::clamp(s1, kMinStretch, kMaxStretch));
  const Eigen::Matrix<double, 3, 2> T = U * s.asDiagonal() * V.transpose();
  return T.transpose();
}

// Where bending projects a vertex's curvature vector c (C x): to its rest length r along c, as
// in projective dynamics' bending, unless c has turned to the other side of the cloth than it
// lies at rest (side: +1 or -1 along the vertex normal n, 0 flat). That sign is what the plain
// projection cannot see: a curved patch pressed into a dent (inverted curvature, same length)
// costs it nothing, and the flipped faces that makes are what a drape must not leave. There the
// target is the rest curvature on its own side.
Vec3 bending_target(const Vec3& c, const Vec3& n, double r, double side) {
  const double l = c.norm();
  if (side != 0 && side * c.dot(n) < 0) return side * r * n;
  return l > 1e-12 ? Vec3(r / l * c) : Vec3::Zero();
}

Vec3 face_normal(const MatX3& V, const MatX3i& F, int f) {
  const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
  const Vec3 n = (b - a).cross(c - a);
  const double l = n.norm();
  return l > 0 ? Vec3(n / l) : Vec3::UnitY();
}

}  // namespace

void Drape::precompute(const TriMesh& rest, const VecX& pin_weight, const InsideTest* obstacle,
                       const DrapeOptions& options) {
  const auto t0 = Clock::now();
  if (rest.V.rows() == 0 || rest.F.rows() == 0)
    throw Error(Status::invalid_argument, "drape: the garment has no vertices or faces");
  if (pin_weight.size() != 0 && pin_weight.size() != rest.V.rows())
    throw Error(Status::invalid_argument, "drape: one pin weight per garment vertex");
  if (!(options.time_step_s > 0) || options.iterations < 1)
    throw Error(Status::invalid_argument, "drape: the time step and iterations must be positive");
  opt_ = options;
  obstacle_ = obstacle && !obstacle->bvh().empty() ? obstacle : nullptr;
  rest_ = rest.V;
  F_ = rest.F;
  const int n = int(rest_.rows()), nf = int(F_.rows());
  edges_ = mesh_edges(F_);
  vertex_edges_.assign(n, {});
  for (int e = 0; e < int(edges_.size()); ++e) {
    vertex_edges_[edges_[e][0]].push_back(e);
    vertex_edges_[edges_[e][1]].push_back(e);
  }
  const VecX area = vertex_areas(rest_, F_);
  const double mean_area = std::max(area.sum() / n, 1e-12);
  mass_ = (options.density_kg_m2 * area.array().max(1e-3 * mean_area)).matrix();
  pin_w_ = pin_weight.size() ? VecX(pin_weight.cwiseMax(0.0).cwiseMin(1.0)) : VecX(VecX::Zero(n));

  const double h2 = options.time_step_s * options.time_step_s;
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(size_t(nf) * 9 + size_t(n) * 2);
  for (int i = 0; i < n; ++i) {
    const double pin = options.pin_stiffness * pin_w_[i] * area[i] / mean_area;
    pin_w_[i] = pin;   // from here on the PD weight of the pin
    trip.emplace_back(i, i, mass_[i] / h2 + pin);
  }
  // Stretch and shear: F^T = G [x0; x1; x2] with G from the rest triangle in its own plane.
  grad_.assign(nf, Eigen::Matrix<double, 2, 3>::Zero());
  tri_w_ = VecX::Zero(nf);
  for (int f = 0; f < nf; ++f) {
    const Vec3 X0 = rest_.row(F_(f, 0)), X1 = rest_.row(F_(f, 1)), X2 = rest_.row(F_(f, 2));
    const Vec3 e1 = X1 - X0, e2 = X2 - X0, nrm = e1.cross(e2);
    const double a = 0.5 * nrm.norm();
    if (!(a > 1e-14) || e1.norm() < 1e-12) continue;
    const Vec3 u = e1.normalized(), v = nrm.cross(e1).normalized();
    Eigen::Matrix2d Dm;
    Dm << e1.dot(u), e2.dot(u), e1.dot(v), e2.dot(v);
    const Eigen::Matrix2d DinvT = Dm.inverse().transpose();
    Eigen::Matrix<double, 2, 3> G;
    G.col(1) = DinvT.col(0);
    G.col(2) = DinvT.col(1);
    G.col(0) = -(G.col(1) + G.col(2));
    grad_[f] = G;
    tri_w_[f] = options.stretch_stiffness * a;
    const Eigen::Matrix3d K = tri_w_[f] * G.transpose() * G;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) trip.emplace_back(F_(f, r), F_(f, c), K(r, c));
  }
  // Bending: the cotangent Laplacian's curvature vector of each vertex keeps its rest length.
  cot_ = cotangent_matrix(rest_, F_);
  const MatX3 CX = cot_ * rest_;
  bend_rest_ = CX.rowwise().norm();
  const MatX3 rest_normals = vertex_normals(rest_, F_);
  bend_side_ = VecX::Zero(n);
  for (int i = 0; i < n; ++i) {
    const double c = CX.row(i).dot(rest_normals.row(i));
    // Curved enough at rest for a side (flat within 10 % of the length: no side).
    if (std::abs(c) > 0.1 * bend_rest_[i] && bend_rest_[i] > 0) bend_side_[i] = c > 0 ? 1 : -1;
  }
  bend_w_ = (options.bend_stiffness / area.array().max(1e-3 * mean_area)).matrix();
  Eigen::SparseMatrix<double> S(n, n);
  S.setFromTriplets(trip.begin(), trip.end());
  bending_ = options.bend_stiffness > 0;
  // Bending's stencil (two rings) triples the factor's fill (4.4k vertices: 129k -> 377k
  // non-zeros in L). Where it is weak against the rest of the matrix, as cloth's bending is
  // against its stretch, it stays out of the matrix and its lag goes to the right-hand side
  // (the fixed point is the same); a stiff one stays in.
  bending_in_matrix_ = false;
  if (bending_) {
    const Eigen::SparseMatrix<double> B = cot_.transpose() * bend_w_.asDiagonal() * cot_;
    double ratio = 0;
    for (int i = 0; i < n; ++i) ratio = std::max(ratio, B.coeff(i, i) / S.coeff(i, i));
    bending_in_matrix_ = ratio > options.bending_out_of_matrix_ratio;
    if (bending_in_matrix_) S += B;
  }
  solver_.compute(S);
  if (solver_.info() != Eigen::Success)
    throw Error(Status::solver_failed, "drape: the system matrix could not be factorized");

  rest_self_.clear();
  for (const EdgeCrossing& c : self_crossings(TriangleBvh(rest))) rest_self_.push_back({c.a * n + c.b, c.triangle});
  std::sort(rest_self_.begin(), rest_self_.end());
  x_ = rest_;
  v_ = MatX3::Zero(n, 3);
  report_ = DrapeReport();
  report_.precompute_ms = ms_since(t0);
  report_.factor_nonzeros = long(solver_.matrixL().nestedExpression().nonZeros());
  report_.bending_in_matrix = bending_in_matrix_;
}

bool Drape::edge_crosses_obstacle(const Vec3& a, const Vec3& b) const {
  const Vec3 d = b - a;
  const double l = d.norm();
  if (!(l > 0)) return false;
  return obstacle_->bvh().raycast(a, d, l).triangle >= 0;
}

int Drape::body_crossing_edges(const MatX3& X) const {
  if (!obstacle_) return 0;
  int count = 0;
  for (const auto& e : edges_) count += edge_crosses_obstacle(X.row(e[0]), X.row(e[1]));
  return count;
}

int Drape::new_self_crossing_edges(const MatX3& X) const {
  const int n = int(X.rows());
  std::set<std::pair<int, int>> edges;
  for (const EdgeCrossing& c : self_crossings(TriangleBvh(TriMesh{X, F_}))) {
    const std::pair<int, int> key{c.a * n + c.b, c.triangle};
    if (!std::binary_search(rest_self_.begin(), rest_self_.end(), key)) edges.insert({c.a, c.b});
  }
  return int(edges.size());
}

void Drape::start(const MatX3& x0, const MatX3& v0) {
  const int n = int(rest_.rows());
  if (x0.rows() != n) throw Error(Status::invalid_argument, "drape: start positions do not match the garment");
  if (v0.size() && v0.rows() != n) throw Error(Status::invalid_argument, "drape: start velocities do not match the garment");
  if (!x0.allFinite()) throw Error(Status::invalid_argument, "drape: start positions are not finite");
  DrapeReport fresh;
  fresh.precompute_ms = report_.precompute_ms;
  fresh.factor_nonzeros = report_.factor_nonzeros;
  fresh.bending_in_matrix = report_.bending_in_matrix;
  report_ = fresh;
  x_ = x0;
  v_ = v0.size() ? v0 : MatX3(MatX3::Zero(n, 3));
  pin_target_ = x0;
  calm_steps_ = 0;
  damping_now_ = opt_.damping;
  peak_kinetic_j_ = 0;
  edge_crossing_.assign(edges_.size(), 0);
  clearance_ = VecX::Zero(n);   // unknown: queried at the first step
  report_.self_crossing_edges_before = new_self_crossing_edges(x_);
  if (!obstacle_) {
    start_cloth();
    return;
  }
  report_.body_crossing_edges_before = body_crossing_edges(x_);
  // Vertices the fit left inside go out first: every later move starts outside.
  for (int i = 0; i < n; ++i) {
    const Vec3 p = x_.row(i);
    ClosestPoint cp;
    const double sd = obstacle_->signed_distance(p, &cp, 0.05);
    if (cp.triangle < 0 || sd >= opt_.thickness_m) continue;
    if (sd < 0) {
      ++report_.vertices_inside_before;
      cp = obstacle_->way_out(p, cp);
    }
    Vec3 dir = sd < 0 ? Vec3(cp.point - p) : Vec3(p - cp.point);
    if (!(dir.norm() > 1e-9)) dir = face_normal(obstacle_->bvh().positions(), obstacle_->bvh().triangles(), cp.triangle);
    x_.row(i) = cp.point + opt_.thickness_m * dir.normalized();
  }
  for (size_t e = 0; e < edges_.size(); ++e)
    edge_crossing_[e] = edge_crosses_obstacle(x_.row(edges_[e][0]), x_.row(edges_[e][1]));
  start_cloth();
}

void Drape::start_cloth() {
  cloth_ = TriangleBvh(TriMesh{x_, F_});
  self_now_.clear();
  const int n = int(x_.rows());
  for (const EdgeCrossing& c : self_crossings(cloth_)) self_now_.insert({c.a * n + c.b, c.triangle});
}

void Drape::local_global(const MatX3& y, MatX3& x) {
  const int n = int(x.rows()), nf = int(F_.rows());
  const double h2 = opt_.time_step_s * opt_.time_step_s;
  Eigen::MatrixXd base(n, 3);
  for (int i = 0; i < n; ++i)
    base.row(i) = (mass_[i] / h2) * y.row(i) + pin_w_[i] * pin_target_.row(i);
  Eigen::MatrixXd rhs(n, 3), P(n, 3);
  for (int it = 0; it < opt_.iterations; ++it) {
    rhs = base;
    for (int f = 0; f < nf; ++f) {
      if (tri_w_[f] == 0) continue;
      Eigen::Matrix3d X;
      for (int k = 0; k < 3; ++k) X.row(k) = x.row(F_(f, k));
      const Eigen::Matrix<double, 2, 3> T = project_stretch(grad_[f] * X);
      const Eigen::Matrix3d r = tri_w_[f] * grad_[f].transpose() * T;
      for (int k = 0; k < 3; ++k) rhs.row(F_(f, k)) += r.row(k);
    }
    if (bending_) {
      const MatX3 CX = cot_ * x;
      const MatX3 normals = vertex_normals(x, F_);
      for (int i = 0; i < n; ++i)
        P.row(i) = bend_w_[i] *
                   bending_target(CX.row(i), normals.row(i), bend_rest_[i], bend_side_[i]).transpose();
      // Out of the matrix, the term's lag: -C^T W C x at this iterate.
      if (!bending_in_matrix_) P -= bend_w_.asDiagonal() * CX;
      rhs += cot_.transpose() * P;
    }
    const Eigen::MatrixXd sol = solver_.solve(rhs);
    x = sol;
  }
}

// How far each vertex may move in this step. Near the obstacle, max_step_motion_m (the exact
// tests after the move catch what it crosses). Farther, as far as no point of its edges and
// faces can reach the obstacle: a point of an edge or face lies within the longest edge L of
// each of its vertices, so it starts at least min(clearance of the face's vertices) - L away,
// and moves no more than its vertices do.
VecX Drape::motion_allowance(const MatX3& prev) const {
  const int n = int(prev.rows());
  VecX near_clear = clearance_, longest = VecX::Zero(n);
  for (const auto& e : edges_) {
    const int a = e[0], b = e[1];
    near_clear[a] = std::min(near_clear[a], clearance_[b]);
    near_clear[b] = std::min(near_clear[b], clearance_[a]);
    const double l = (prev.row(a) - prev.row(b)).norm();
    longest[a] = std::max(longest[a], l);
    longest[b] = std::max(longest[b], l);
  }
  // A second ring: the faces around a vertex reach the neighbours of its neighbours.
  VecX allow = near_clear;
  for (const auto& e : edges_) {
    allow[e[0]] = std::min(allow[e[0]], near_clear[e[1]]);
    allow[e[1]] = std::min(allow[e[1]], near_clear[e[0]]);
  }
  for (int i = 0; i < n; ++i)
    allow[i] = std::max(opt_.max_step_motion_m, allow[i] - 2 * longest[i] - opt_.thickness_m);
  return allow;
}

void Drape::contact(const MatX3& prev, MatX3& x) {
  const int n = int(x.rows());
  const double near = opt_.thickness_m + opt_.max_step_motion_m + 0.001;
  const VecX allow = obstacle_ ? motion_allowance(prev) : VecX::Constant(n, opt_.max_step_motion_m);
  for (int i = 0; i < n; ++i) {
    const Vec3 p0 = prev.row(i);
    Vec3 d = Vec3(x.row(i)) - p0;
    const double len = d.norm(), cap = allow[i];
    if (len > cap) d *= cap / len;
    Vec3 q = p0 + d;
    if (obstacle_) {
      // Clearance is a lower bound on the distance to the obstacle: where it stays above `near`
      // after this move, the whole path and its end keep clear. (Queried again from there on,
      // although the thickness would do: fresh clearances let the far cloth move further per
      // step, see motion_allowance(); skipping down to the thickness slowed a free fall 135 ->
      // 217 steps.)
      const double before = clearance_[i];
      clearance_[i] -= d.norm();
      if (clearance_[i] >= near) {
        x.row(i) = q;
        continue;
      }
      ClosestPoint cp = obstacle_->bvh().closest(q, kClearanceQuery_m);
      clearance_[i] = cp.triangle >= 0 ? cp.distance : kClearanceQuery_m;
      if (cp.triangle >= 0 && cp.distance < opt_.thickness_m + 1e-4) {
        const double sd = obstacle_->signed_distance(q, &cp, near);
        if (cp.triangle >= 0 && sd < opt_.thickness_m) {
          if (sd < 0) cp = obstacle_->way_out(q, cp);
          Vec3 nrm = sd < 0 ? Vec3(cp.point - q) : Vec3(q - cp.point);
          if (!(nrm.norm() > 1e-9))
            nrm = face_normal(obstacle_->bvh().positions(), obstacle_->bvh().triangles(), cp.triangle);
          nrm.normalize();
          Vec3 qn = cp.point + opt_.thickness_m * nrm;
          const double depth = (qn - q).norm();
          // Coulomb friction on this step's tangential motion, stronger where a loading
          // region carries the cloth.
          const double mu = opt_.friction * (1.0 + (pin_w_[i] > 0 ? 1.0 : 0.0));
          const Vec3 step = qn - p0;
          const Vec3 tangential = step - step.dot(nrm) * nrm;
          const double tl = tangential.norm();
          if (tl <= mu * depth) qn -= tangential;
          else qn -= tangential * (mu * depth / tl);
          q = qn;
          clearance_[i] = 0;
        }
      }
      // Continuous for the vertex: its straight path must not pass through the obstacle. A path
      // shorter than the clearances at its two ends lies within their balls, clear of it.
      const Vec3 path = q - p0;
      const double pl = path.norm();
      if (pl > 1e-12 && pl >= std::max(before, 0.0) + clearance_[i] &&
          obstacle_->bvh().raycast(p0, path, pl).triangle >= 0) {
        q = p0;
        clearance_[i] = 0;
      }
    }
    x.row(i) = q;
  }
}

void Drape::push_out_crossing_edges(MatX3& x) {
  // Edges that cross the obstacle (left by the fit) leave it at their deepest point.
  const int n = int(x.rows());
  MatX3 push = MatX3::Zero(n, 3);
  bool any = false;
  for (size_t e = 0; e < edges_.size(); ++e) {
    if (!edge_crossing_[e]) continue;
    const int ia = edges_[e][0], ib = edges_[e][1];
    const Vec3 a = x.row(ia), b = x.row(ib);
    const double l = (b - a).norm();
    double deepest = 0;
    Vec3 move = Vec3::Zero();
    for (int k = 1; k < 8; ++k) {
      const Vec3 s = a + (k / 8.0) * (b - a);
      ClosestPoint cp;
      const double sd = obstacle_->signed_distance(s, &cp, l);
      if (cp.triangle < 0 || sd >= deepest) continue;
      deepest = sd;
      cp = obstacle_->way_out(s, cp);
      const Vec3 out = cp.point - s;
      move = out + opt_.thickness_m * out.normalized();
    }
    if (deepest == 0) {
      // Only grazing the surface between the samples: lift by the thickness.
      const RayHit hit = obstacle_->bvh().raycast(a, b - a, l);
      if (hit.triangle < 0) continue;
      move = opt_.thickness_m * face_normal(obstacle_->bvh().positions(), obstacle_->bvh().triangles(), hit.triangle);
    }
    for (const int v : {ia, ib})
      if (move.squaredNorm() > push.row(v).squaredNorm()) push.row(v) = move;
    any = true;
  }
  if (!any) return;
  x += push;
  clearance_ -= push.rowwise().norm();
}

int Drape::guard_crossings(const MatX3& prev, MatX3& x) {
  const int n = int(x.rows()), nf = int(F_.rows());
  std::vector<char> moved(n, 0);
  for (int i = 0; i < n; ++i) moved[i] = (x.row(i) - prev.row(i)).squaredNorm() > 0;
  int taken_back = 0;
  bool self_phase = false;   // reverts now are the self-crossing guard's
  // Vertices changed since the last self-crossing check: only pairs of faces touching them can
  // cross differently from what that check found.
  std::vector<char> dirty(n, 0);
  auto revert = [&](int v, std::vector<int>& changed) {
    if (!moved[v]) return;
    if (clearance_.size()) clearance_[v] -= (x.row(v) - prev.row(v)).norm();
    x.row(v) = prev.row(v);
    moved[v] = 0;
    dirty[v] = 1;
    ++taken_back;
    if (self_phase) ++report_.moves_taken_back_self;
    changed.push_back(v);
  };
  // Edges to check: every edge with a moved end, first; then those of vertices taken back.
  std::vector<int> check;
  for (size_t e = 0; e < edges_.size(); ++e)
    if (moved[edges_[e][0]] || moved[edges_[e][1]]) check.push_back(int(e));
  std::vector<char> moved_face(nf, 0), flagged(nf, 0);
  std::vector<EdgeCrossing> found;   // the crossings at x of pairs with a moved face
  bool first_check = true;
  // Brings `found` up to date at x (all moved faces the first time, then the faces touching a
  // changed vertex) and returns the crossings it had to recompute.
  auto check_self = [&]() {
    for (int f = 0; f < nf; ++f) {
      const bool d = dirty[F_(f, 0)] || dirty[F_(f, 1)] || dirty[F_(f, 2)];
      flagged[f] = first_check ? moved_face[f] : d;
    }
    cloth_.refit(x);
    std::vector<EdgeCrossing> fresh = self_crossings(cloth_, flagged.data());
    if (first_check) {
      found = fresh;
    } else {
      found.erase(std::remove_if(found.begin(), found.end(), [&](const EdgeCrossing& c) {
        return dirty[c.a] || dirty[c.b] || dirty[F_(c.triangle, 0)] || dirty[F_(c.triangle, 1)] || dirty[F_(c.triangle, 2)];
      }), found.end());
      found.insert(found.end(), fresh.begin(), fresh.end());
      sort_crossings(found);
    }
    std::fill(dirty.begin(), dirty.end(), 0);
    first_check = false;
    return fresh;
  };
  auto any_moved_face = [&]() {
    bool any = false;
    for (int f = 0; f < nf; ++f) {
      moved_face[f] = moved[F_(f, 0)] || moved[F_(f, 1)] || moved[F_(f, 2)];
      any = any || moved_face[f];
    }
    return any;
  };
  for (int round = 0; round < kGuardRounds; ++round) {
    std::vector<int> changed;
    auto t_body = Clock::now();
    while (!check.empty() && obstacle_) {
      changed.clear();
      for (const int e : check) {
        if (edge_crossing_[e]) continue;   // crossed before the step: being pushed out
        const int a = edges_[e][0], b = edges_[e][1];
        if (!moved[a] && !moved[b]) continue;
        // The point at t along the edge lies within t L of one end and (1 - t) L of the other:
        // the balls of the ends' clearances cover the edge where they sum to more than L.
        const double length = (x.row(a) - x.row(b)).norm();
        if (clearance_[a] + clearance_[b] > length + 1e-4) continue;
        if (edge_crosses_obstacle(x.row(a), x.row(b))) {
          // One end taken back, where that clears the edge (the other end keeps its move: a
          // cloth stopped whole at every touch jams and crumples), else both.
          if (moved[a] && !edge_crosses_obstacle(prev.row(a), x.row(b))) {
            revert(a, changed);
          } else if (moved[b] && !edge_crosses_obstacle(x.row(a), prev.row(b))) {
            revert(b, changed);
          } else {
            revert(a, changed);
            revert(b, changed);
          }
        }
      }
      check.clear();
      for (const int v : changed)
        for (const int e : vertex_edges_[v]) check.push_back(e);
    }
    report_.body_guard_ms += ms_since(t_body);
    if (!opt_.self_crossing_guard) break;
    const auto t_self = Clock::now();
    // New crossings of the cloth through itself: those the step began with are left alone.
    if (first_check && !any_moved_face()) break;
    const std::vector<EdgeCrossing> fresh = check_self();
    changed.clear();
    self_phase = true;
    for (const EdgeCrossing& c : fresh) {
      if (self_now_.count({c.a * n + c.b, c.triangle})) continue;
      revert(c.a, changed);
      revert(c.b, changed);
      for (int k = 0; k < 3; ++k) revert(F_(c.triangle, k), changed);
    }
    self_phase = false;
    report_.self_guard_ms += ms_since(t_self);
    if (changed.empty()) break;
    for (const int v : changed)
      for (const int e : vertex_edges_[v]) check.push_back(e);
    if (round == kGuardRounds - 1) {
      // Still not settled: the step is taken back whole (the state before it was clean).
      for (int i = 0; i < n; ++i) revert(i, changed);
    }
  }
  if (opt_.self_crossing_guard) {
    const auto t_self = Clock::now();
    // The crossings at x: those of faces that did not move, and those found among the rest.
    if (any_moved_face()) {
      if (first_check || std::find(dirty.begin(), dirty.end(), 1) != dirty.end()) check_self();
      for (auto it = self_now_.begin(); it != self_now_.end();) {
        const int a = it->first / n, b = it->first % n;
        if (moved[a] || moved[b] || moved_face[it->second]) it = self_now_.erase(it);
        else ++it;
      }
      for (const EdgeCrossing& c : found) self_now_.insert({c.a * n + c.b, c.triangle});
    }
    report_.self_guard_ms += ms_since(t_self);
  }
  return taken_back;
}

bool Drape::step() {
  const auto t0 = Clock::now();
  const double h = opt_.time_step_s;
  const int n = int(x_.rows());
  const MatX3 prev = x_;
  v_ *= 1.0 - damping_now_;
  MatX3 y = x_ + h * v_;
  y.col(1).array() -= h * h * opt_.gravity_m_s2;
  MatX3 x = y;
  auto t = Clock::now();
  local_global(y, x);
  report_.solve_ms += ms_since(t);
  t = Clock::now();
  contact(prev, x);
  if (obstacle_) push_out_crossing_edges(x);
  report_.contact_ms += ms_since(t);
  report_.moves_taken_back += guard_crossings(prev, x);
  if (obstacle_)
    for (size_t e = 0; e < edges_.size(); ++e)
      if (edge_crossing_[e]) edge_crossing_[e] = edge_crosses_obstacle(x.row(edges_[e][0]), x.row(edges_[e][1]));
  v_ = (x - prev) / h;
  x_ = x;
  double vmax = 0, ke = 0;
  for (int i = 0; i < n; ++i) {
    const double s2 = v_.row(i).squaredNorm();
    vmax = std::max(vmax, s2);
    ke += 0.5 * mass_[i] * s2;
  }
  vmax = std::sqrt(vmax);
  ++report_.steps;
  report_.residual_speed_m_s = vmax;
  report_.residual_motion_m = vmax * h;
  report_.max_motion_m = std::max(report_.max_motion_m, vmax * h);
  report_.kinetic_energy_j = ke;
  const double ms = ms_since(t0);
  report_.ms += ms;
  report_.max_step_ms = std::max(report_.max_step_ms, ms);
  calm_steps_ = vmax < opt_.rest_speed_m_s && ke < opt_.rest_kinetic_j ? calm_steps_ + 1 : 0;
  // Once the fall is over, what still creeps is free folds drifting along near-neutral modes
  // (bending is weak) and the contact and guards against the solve, not the fall: damp it harder.
  // (Measured on the bench's 4.4k garment: waiting for the energy to stall as well, the damping
  // flipped up and down every other step and the creep went on for 120 more steps.)
  peak_kinetic_j_ = std::max(peak_kinetic_j_, ke);
  const bool stalled = ke < 0.5 * peak_kinetic_j_ && vmax < kCreepFactor * opt_.rest_speed_m_s;
  damping_now_ = stalled ? std::min(opt_.max_damping, damping_now_ + opt_.damping_growth)
                         : std::max(opt_.damping, damping_now_ - opt_.damping_growth);
  report_.at_rest = calm_steps_ >= opt_.rest_steps;
  return report_.at_rest;
}

const DrapeReport& Drape::run() {
  while (!done()) step();
  finish();
  return report_;
}

void Drape::finish() {
  report_.body_crossing_edges_after = body_crossing_edges(x_);
  report_.self_crossing_edges_after = new_self_crossing_edges(x_);
  report_.vertices_inside_after = 0;
  if (obstacle_)
    for (int i = 0; i < x_.rows(); ++i)
      report_.vertices_inside_after += obstacle_->signed_distance(x_.row(i), nullptr, 0.05) < 0;
}

double Drape::energy() const {
  const int n = int(x_.rows()), nf = int(F_.rows());
  double e = 0;
  for (int i = 0; i < n; ++i) {
    e += 0.5 * mass_[i] * v_.row(i).squaredNorm() + mass_[i] * opt_.gravity_m_s2 * x_(i, 1);
    e += 0.5 * pin_w_[i] * (x_.row(i) - pin_target_.row(i)).squaredNorm();
  }
  for (int f = 0; f < nf; ++f) {
    if (tri_w_[f] == 0) continue;
    Eigen::Matrix3d X;
    for (int k = 0; k < 3; ++k) X.row(k) = x_.row(F_(f, k));
    const Eigen::Matrix<double, 2, 3> Ft = grad_[f] * X;
    e += 0.5 * tri_w_[f] * (Ft - project_stretch(Ft)).squaredNorm();
  }
  if (!bending_) return e;
  const MatX3 CX = cot_ * x_;
  const MatX3 normals = vertex_normals(x_, F_);
  for (int i = 0; i < n; ++i) {
    const Vec3 c = CX.row(i);
    const Vec3 target = bending_target(c, normals.row(i), bend_rest_[i], bend_side_[i]);
    e += 0.5 * bend_w_[i] * (c - target).squaredNorm();
  }
  return e;
}

}  // namespace gf
