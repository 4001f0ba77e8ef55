#include "local_adjust.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace gf {

namespace {

// Keeps the normal equations positive definite on pieces of G that carry no constraint (they
// then stay where they are); far below the stiffness of any smooth mode of L^T L.
constexpr double kRegularization = 1e-9;
constexpr double kMaxPenetrationWeight = 1e3;

Vec3 interpolated_normal(const MatX3i& F, const MatX3& N, int f, const Vec3& bary) {
  Vec3 n = Vec3::Zero();
  for (int k = 0; k < 3; ++k) n += bary[k] * N.row(F(f, k)).transpose();
  const double len = n.norm();
  return len > 0 ? Vec3(n / len) : n;
}

int find_root(std::vector<int>& p, int x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}

// A garment vertex inside the body, and where §5.3 puts it: its closest body point, pushed
// out along the body normal.
struct InsideHit {
  int vertex;
  Vec3 target;
};

// A covered body vertex outside G (§5.3, second case): the point of G closest to it (Eq. 1,
// barycentric in a garment triangle) is to move onto it, pushed out along its normal.
struct CoverHit {
  int body_vertex;
  int triangle;
  Vec3 bary;
  Vec3 target;
};

}  // namespace

void LocalAdjuster::precompute(const TriMesh& rest) {
  const int n = int(rest.V.rows());
  if (n == 0 || rest.F.rows() == 0)
    throw Error(Status::invalid_argument, "local adjustment needs a garment with triangles");
  if (rest.F.minCoeff() < 0 || rest.F.maxCoeff() >= n)
    throw Error(Status::invalid_argument, "garment face indices are out of range");
  if (!rest.V.allFinite())
    throw Error(Status::invalid_argument, "garment positions are not finite");
  n_ = n;
  F_ = rest.F;
  ready_ = false;

  // Eq. 3 with cotangent weights, each row normalised (L = I - W, sum_j w_ij = 1), so that
  // Laplacian coordinates are lengths and constraint weights lambda ~ 1 balance them.
  const SparseMat C = cotangent_matrix(rest.V, rest.F);
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(C.nonZeros() + 9 * size_t(rest.F.rows()));
  VecX diag = VecX::Zero(n);
  for (int k = 0; k < C.outerSize(); ++k)
    for (SparseMat::InnerIterator it(C, k); it; ++it)
      if (it.row() != it.col()) diag[it.row()] += it.value();
  for (int k = 0; k < C.outerSize(); ++k)
    for (SparseMat::InnerIterator it(C, k); it; ++it)
      if (it.row() != it.col() && diag[it.row()] > 0)
        trip.emplace_back(it.row(), it.col(), -it.value() / diag[it.row()]);
  for (int i = 0; i < n; ++i)
    if (diag[i] > 0) trip.emplace_back(i, i, 1.0);
  L_.resize(n, n);
  L_.setFromTriplets(trip.begin(), trip.end());

  // Pattern of every pair of vertices sharing a face (explicit zeros): constraint terms on a
  // vertex, an edge or a triangle of G then never add entries, and the symbolic factorization
  // of the normal equations is done once, here.
  trip.clear();
  for (int f = 0; f < rest.F.rows(); ++f)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) trip.emplace_back(rest.F(f, a), rest.F(f, b), 0.0);
  for (int i = 0; i < n; ++i) trip.emplace_back(i, i, kRegularization);
  SparseMat pattern(n, n);
  pattern.setFromTriplets(trip.begin(), trip.end());
  K0_ = SparseMat(L_.transpose() * L_) + pattern;
  K0_.makeCompressed();
  K_ = K0_;
  solver_.analyzePattern(K_);
  if (solver_.info() != Eigen::Success)
    throw Error(Status::solver_failed, "could not analyse the local adjustment system");

  // Open boundary vertices (an edge used by one face only), and patches of faces joined by
  // edges that both faces traverse in opposite directions (consistently oriented).
  boundary_.assign(n, 0);
  const int nf = int(rest.F.rows());
  std::vector<int> root(nf);
  for (int f = 0; f < nf; ++f) root[f] = f;
  {
    struct Half {
      int lo, hi, face;
      bool forward;
    };
    std::vector<Half> half;
    half.reserve(3 * size_t(nf));
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        const int i = rest.F(f, k), j = rest.F(f, (k + 1) % 3);
        half.push_back({std::min(i, j), std::max(i, j), f, i < j});
      }
    std::sort(half.begin(), half.end(), [](const Half& a, const Half& b) {
      return a.lo != b.lo ? a.lo < b.lo : a.hi < b.hi;
    });
    for (size_t s = 0; s < half.size();) {
      size_t e = s;
      while (e < half.size() && half[e].lo == half[s].lo && half[e].hi == half[s].hi) ++e;
      if (e - s == 1) boundary_[half[s].lo] = boundary_[half[s].hi] = 1;
      if (e - s == 2 && half[s].forward != half[s + 1].forward) {
        const int a = find_root(root, half[s].face), b = find_root(root, half[s + 1].face);
        if (a != b) root[a] = b;
      }
      s = e;
    }
  }
  patch_.assign(nf, -1);
  std::vector<int> id(nf, -1);
  patches_ = 0;
  for (int f = 0; f < nf; ++f) {
    const int r = find_root(root, f);
    if (id[r] < 0) id[r] = patches_++;
    patch_[f] = id[r];
  }
  ready_ = true;
}

int LocalAdjuster::entry(int row, int col) const {
  const int* inner = K_.innerIndexPtr();
  const int begin = K_.outerIndexPtr()[col], end = K_.outerIndexPtr()[col + 1];
  const int* it = std::lower_bound(inner + begin, inner + end, row);
  if (it == inner + end || *it != row)
    throw Error(Status::invalid_argument,
                "a surface constraint's vertices must belong to one face of the garment");
  return int(it - inner);
}

void LocalAdjuster::add_constraint_terms(const SurfaceConstraint& c) {
  double* value = K_.valuePtr();
  for (int a = 0; a < 3; ++a) {
    if (c.vertex[a] < 0) continue;
    for (int b = 0; b < 3; ++b) {
      if (c.vertex[b] < 0) continue;
      value[entry(c.vertex[a], c.vertex[b])] += c.lambda * c.weight[a] * c.weight[b];
    }
  }
}

MatX3 LocalAdjuster::adjust(const MatX3& start, const TriMesh& body, const InsideTest& body_inside,
                            const MatX3& body_normals, const VecX& region_t,
                            const AdjustOptions& options,
                            const std::vector<SurfaceConstraint>& extra, AdjustReport* report) {
  if (!ready_) throw Error(Status::not_ready, "local adjustment was run before precompute");
  if (start.rows() != n_)
    throw Error(Status::invalid_argument, "the garment to adjust has a different vertex count");
  if (!start.allFinite())
    throw Error(Status::invalid_argument, "the garment to adjust has non-finite positions");
  const int nb = int(body.V.rows());
  if (nb == 0 || body.F.rows() == 0 || body_inside.bvh().empty())
    throw Error(Status::invalid_argument, "local adjustment needs a body with triangles");
  if (body_normals.rows() != nb)
    throw Error(Status::invalid_argument, "local adjustment needs one normal per body vertex");
  if (region_t.size() != 0 && region_t.size() != nb)
    throw Error(Status::invalid_argument,
                "the loading coefficients must have one value per body vertex");
  if (!(options.offset_m >= 0) || !(options.search_radius_m >= 0) ||
      !(options.cover_distance_m >= 0) || !(options.penetration_weight > 0))
    throw Error(Status::invalid_argument, "local adjustment options must not be negative");
  for (const auto& c : extra)
    for (int k = 0; k < 3; ++k)
      if (c.vertex[k] >= n_ || c.vertex[k] < -1 || !c.target.allFinite() || !(c.lambda >= 0))
        throw Error(Status::invalid_argument, "a surface constraint is out of range or not finite");
  AdjustReport local_report;
  AdjustReport& rep = report ? *report : local_report;
  rep = AdjustReport{};

  const TriangleBvh& body_bvh = body_inside.bvh();
  const int max_iterations = std::clamp(options.max_iterations, 1, 100);

  // Outward side of G's faces: away from the body. Each consistently oriented patch by an
  // area-weighted vote of its faces against the body normal at their closest body points; a
  // face near the body that clearly disagrees with its patch (the upper layer of a folded
  // collar or lapel, which faces the body) follows the body instead.
  const int nf = int(F_.rows());
  std::vector<double> vote(patches_, 0.0), face_cos(nf, 0.0);
  std::vector<char> face_near(nf, 0);
  for (int f = 0; f < nf; ++f) {
    const Vec3 a = start.row(F_(f, 0)), b = start.row(F_(f, 1)), c = start.row(F_(f, 2));
    const Vec3 nf2 = (b - a).cross(c - a);   // 2 area
    const ClosestPoint cp = body_bvh.closest((a + b + c) / 3.0, 0.1);
    if (cp.triangle < 0) continue;
    const double cosang = nf2.dot(interpolated_normal(body.F, body_normals, cp.triangle, cp.bary));
    vote[patch_[f]] += cosang;
    face_cos[f] = nf2.norm() > 0 ? cosang / nf2.norm() : 0.0;
    face_near[f] = cp.distance < options.cover_distance_m;
  }
  std::vector<double> side(nf);
  for (int f = 0; f < nf; ++f) {
    side[f] = vote[patch_[f]] < 0 ? -1.0 : 1.0;
    if (face_near[f] && std::abs(face_cos[f]) > 0.5) side[f] = face_cos[f] < 0 ? -1.0 : 1.0;
  }

  // §5.2: matching pairs from the aligned garment, with normals of its smoothed copy; the
  // pairs in loading regions pull G onto the body (Eq. 8 weights), a little outside it.
  const TriMesh start_mesh{start, F_};
  MatX3 normals = smoothed_normals(start_mesh, 5, 2.0);
  {
    VecX vertex_side = VecX::Zero(n_);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) vertex_side[F_(f, k)] += side[f];
    for (int i = 0; i < n_; ++i)
      if (vertex_side[i] < 0) normals.row(i) *= -1.0;
  }
  const MatchingPairs pairs = match_garment_to_body(start_mesh, normals, body, body_normals,
                                                    body_bvh, region_t, options.search_radius_m);
  std::vector<SurfaceConstraint> fixed = extra;
  for (int i = 0; i < n_; ++i) {
    if (!(pairs.weight[i] > 0)) continue;
    const Vec3 nh = interpolated_normal(body.F, body_normals, pairs.triangle[i], pairs.bary.row(i));
    fixed.push_back({Eigen::Vector3i(i, -1, -1), Vec3(1, 0, 0),
                     Vec3(pairs.point.row(i).transpose() + options.offset_m * nh), pairs.weight[i]});
    ++rep.loading_constraints;
  }

  // Body vertices that G may cover: near G's bounding box at the start (G moves by millimetres
  // to centimetres here).
  Eigen::AlignedBox3d box;
  for (int i = 0; i < n_; ++i) box.extend(Vec3(start.row(i).transpose()));
  const double reach = options.cover_distance_m + 0.03;
  box.min().array() -= reach;
  box.max().array() += reach;
  std::vector<int> near_body;
  for (int b = 0; b < nb; ++b)
    if (box.contains(Vec3(body.V.row(b).transpose()))) near_body.push_back(b);

  TriangleBvh garment_bvh(start_mesh);
  std::vector<InsideHit> inside;
  std::vector<CoverHit> outside;
  MatX3 face_normal(F_.rows(), 3);
  auto detect = [&](const MatX3& X, bool refit) {
    inside.clear();
    outside.clear();
    for (int i = 0; i < n_; ++i) {
      ClosestPoint cp;
      const double sd = body_inside.signed_distance(X.row(i), &cp);
      if (sd < 0 && cp.triangle >= 0)
        inside.push_back({i, cp.point + options.offset_m *
                                            interpolated_normal(body.F, body_normals, cp.triangle, cp.bary)});
    }
    if (refit) garment_bvh.refit(X);
    for (int f = 0; f < nf; ++f) {
      const Vec3 a = X.row(F_(f, 0)), b = X.row(F_(f, 1)), c = X.row(F_(f, 2));
      const Vec3 n2 = (b - a).cross(c - a);
      const double len = n2.norm();
      const Vec3 u = len > 0 ? Vec3(side[f] * n2 / len) : Vec3::Zero();
      face_normal.row(f) = u.transpose();
    }
    for (int bv : near_body) {
      const Vec3 q = body.V.row(bv);
      const ClosestPoint cp = garment_bvh.closest(q, options.cover_distance_m);
      if (cp.triangle < 0) continue;
      const int f = cp.triangle;
      if (boundary_[F_(f, 0)] || boundary_[F_(f, 1)] || boundary_[F_(f, 2)]) continue;
      const Vec3 nout = face_normal.row(f);
      const Vec3 nb_v = body_normals.row(bv);
      // Outside G along its outward normal, in front of the face rather than beside its edge
      // (not a finger beyond a cuff), where the body faces the same way (not a torso vertex
      // next to the inner side of a sleeve).
      const double out = (q - cp.point).dot(nout);
      if (getenv("LA_DEBUG2") && out > 0) fprintf(stderr, "OUT %.4f %.3f %.3f %d\n", out, out / cp.distance, nb_v.dot(nout), refit);
      if (out > 0 && out >= 0.5 * cp.distance && nb_v.dot(nout) > 0.5)
        outside.push_back({bv, f, cp.bary, q + options.offset_m * nb_v});
    }
  };

  std::vector<int> pen_of(n_, -1), cover_of(nb, -1);
  std::vector<SurfaceConstraint> pen, cover;
  MatX3 X = start;
  detect(X, false);
  rep.garment_inside_start = int(inside.size());
  rep.body_outside_start = int(outside.size());
  bool detected_current = true;
  for (int it = 0; it < max_iterations; ++it) {
    if (it > 0) {
      detect(X, true);
      detected_current = true;
    }
    if (inside.empty() && outside.empty() && (it > 0 || fixed.empty())) {
      rep.converged = true;
      break;
    }
    // §5.3: new penetrations get a constraint; ones that persist are pulled harder. Earlier
    // constraints stay, so that what was fixed stays fixed.
    for (const auto& h : inside) {
      int& k = pen_of[h.vertex];
      if (k < 0) {
        k = int(pen.size());
        pen.push_back({Eigen::Vector3i(h.vertex, -1, -1), Vec3(1, 0, 0), h.target,
                       options.penetration_weight});
      } else {
        pen[k].target = h.target;
        pen[k].lambda = std::min(2.0 * pen[k].lambda, kMaxPenetrationWeight);
      }
    }
    for (const auto& h : outside) {
      int& k = cover_of[h.body_vertex];
      const SurfaceConstraint c{Eigen::Vector3i(F_(h.triangle, 0), F_(h.triangle, 1), F_(h.triangle, 2)),
                                h.bary, h.target, options.penetration_weight};
      if (k < 0) {
        k = int(cover.size());
        cover.push_back(c);
      } else {
        const double lambda = std::min(2.0 * cover[k].lambda, kMaxPenetrationWeight);
        cover[k] = c;
        cover[k].lambda = lambda;
      }
    }

    // Normal equations of ||L x - L start||^2 + sum lambda ||A x - b||^2 (Eq. 4 with T_i = I),
    // solved for the displacement u = x - start: (L^T L + A^T Lambda A) u = A^T Lambda (b - A start).
    std::copy(K0_.valuePtr(), K0_.valuePtr() + K0_.nonZeros(), K_.valuePtr());
    MatX3 rhs = MatX3::Zero(n_, 3);
    auto add = [&](const SurfaceConstraint& c) {
      add_constraint_terms(c);
      Vec3 r = c.target;
      for (int k = 0; k < 3; ++k)
        if (c.vertex[k] >= 0) r -= c.weight[k] * start.row(c.vertex[k]).transpose();
      for (int k = 0; k < 3; ++k)
        if (c.vertex[k] >= 0) rhs.row(c.vertex[k]) += (c.lambda * c.weight[k] * r).transpose();
    };
    if (getenv("LA_DEBUG")) {
      for (const auto& c : cover) { Vec3 p = Vec3::Zero(); for (int k = 0; k < 3; ++k) p += c.weight[k] * start.row(c.vertex[k]).transpose();
        fprintf(stderr, "cover it%d p %.3f %.3f %.3f -> %.3f %.3f %.3f d %.3f lam %.1f\n", it, p.x(), p.y(), p.z(), c.target.x(), c.target.y(), c.target.z(), (p - c.target).norm(), c.lambda); }
      for (const auto& c : fixed) { Vec3 p = start.row(c.vertex[0]).transpose();
        if ((p - c.target).norm() > 0.02) fprintf(stderr, "load v%d %.3f %.3f %.3f -> %.3f %.3f %.3f d %.3f lam %.2f\n", c.vertex[0], p.x(), p.y(), p.z(), c.target.x(), c.target.y(), c.target.z(), (p - c.target).norm(), c.lambda); }
      for (const auto& c : pen) { Vec3 p = start.row(c.vertex[0]).transpose();
        if ((p - c.target).norm() > 0.01) fprintf(stderr, "pen v%d %.3f %.3f %.3f -> %.3f %.3f %.3f d %.3f lam %.2f\n", c.vertex[0], p.x(), p.y(), p.z(), c.target.x(), c.target.y(), c.target.z(), (p - c.target).norm(), c.lambda); }
    }
    for (const auto& c : fixed) add(c);
    for (const auto& c : pen) add(c);
    for (const auto& c : cover) add(c);
    solver_.factorize(K_);
    if (solver_.info() != Eigen::Success)
      throw Error(Status::solver_failed, "the local adjustment system could not be factorized");
    const MatX3 u = solver_.solve(rhs);
    if (!u.allFinite())
      throw Error(Status::solver_failed, "the local adjustment solve gave non-finite positions");
    X = start + u;
    rep.iterations = it + 1;
    detected_current = false;
  }
  if (!detected_current) {
    detect(X, true);
    rep.converged = inside.empty() && outside.empty();
  }
  rep.garment_inside = int(inside.size());
  rep.body_outside = int(outside.size());
  rep.penetration_constraints = int(pen.size());
  rep.cover_constraints = int(cover.size());
  return X;
}

}  // namespace gf
