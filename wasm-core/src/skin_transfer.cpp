#include "skin_transfer.h"

#include <Eigen/SparseCholesky>
#include <algorithm>
#include <cmath>
#include <unordered_map>

#include "laplacian.h"

namespace gf {

namespace {

// Where the cloth touches the body its closest point's weights hold, this much against the mean
// of its neighbours'; off the body the data term fades to a floor, which keeps a piece that is
// nowhere near the body solvable (it then takes its mean closest-point weights).
constexpr double kContactWeight = 20;
constexpr double kFreeWeight = 1e-4;

}  // namespace

SkinWeights transfer_skin_weights(const TriMesh& garment, const TriMesh& body,
                                  const TriangleBvh& body_bvh, const SkinWeights& body_weights,
                                  const SkinTransferOptions& options) {
  const int nb = int(body.V.rows()), n = int(garment.V.rows());
  if (body_weights.joint.rows() != nb || body_weights.weight.rows() != nb)
    throw Error(Status::invalid_argument, "the skin weights need one row per body vertex");
  if (body_bvh.empty() || n == 0) throw Error(Status::invalid_argument, "skin transfer needs a body and a garment");
  for (int v = 0; v < nb; ++v) {
    double sum = 0;
    for (int k = 0; k < 4; ++k) {
      const double w = body_weights.weight(v, k);
      if (!(w >= 0) || !std::isfinite(w) || body_weights.joint(v, k) < 0)
        throw Error(Status::invalid_argument, "body vertex " + std::to_string(v) +
                                                  " has a negative or non-finite skin weight");
      sum += w;
    }
    if (!(sum > 0))
      throw Error(Status::invalid_argument,
                  "body vertex " + std::to_string(v) + " has no skin weight (no joint moves it)");
  }

  // The garment's inward side, per connected piece: where most of its vertices see the body.
  const MatX3 normal = vertex_normals(garment.V, garment.F);
  const auto edges = mesh_edges(garment.F);
  std::vector<int> piece(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) piece[size_t(i)] = i;
  auto root = [&](int x) {
    while (piece[size_t(x)] != x) x = piece[size_t(x)] = piece[size_t(piece[size_t(x)])];
    return x;
  };
  for (const auto& e : edges) piece[size_t(root(e[0]))] = root(e[1]);
  std::vector<ClosestPoint> closest(static_cast<size_t>(n));
  VecX facing = VecX::Zero(n);
  for (int i = 0; i < n; ++i) {
    closest[size_t(i)] = body_bvh.closest(garment.V.row(i).transpose());
    if (closest[size_t(i)].triangle < 0) throw Error(Status::invalid_argument, "skin transfer found no body point");
    facing[root(i)] += normal.row(i).dot(closest[size_t(i)].point - garment.V.row(i).transpose());
  }

  // The body point a vertex covers: the first body surface behind the cloth, where that is not
  // much farther than the closest point. Cloth pressed between two parts of the body (a shirt's
  // side under an arm hanging against it) is closer to the arm at places, but covers the torso.
  // Where the two parts overlap (the arm cuts into the torso) the cloth may lie inside the arm:
  // the first surface entered behind it, past the arm's.
  std::vector<RayHit> hits;
  auto covered = [&](int i) {
    ClosestPoint cp = closest[size_t(i)];
    const Vec3 x = garment.V.row(i).transpose();
    const Vec3 inward = (facing[root(i)] >= 0 ? 1.0 : -1.0) * normal.row(i).transpose();
    if (!(inward.norm() > 0.5)) return cp;
    body_bvh.line_hits(x, inward, hits);
    for (const RayHit& h : hits) {
      if (h.t < 0) continue;
      if (h.t > cp.distance + options.free_m) break;
      const Vec3 a = body.V.row(body.F(h.triangle, 0)), b = body.V.row(body.F(h.triangle, 1)),
                 c = body.V.row(body.F(h.triangle, 2));
      if (!((b - a).cross(c - a).dot(inward) < 0)) continue;   // leaving a part of the body
      cp.triangle = h.triangle;
      cp.bary = h.bary;
      cp.point = x + h.t * inward;
      cp.distance = h.t;
      break;
    }
    return cp;
  };

  // Their weights, over the joints any of them uses (columns).
  std::unordered_map<int, int> column;
  std::vector<int> joint_of;
  std::vector<std::vector<std::pair<int, double>>> sparse(static_cast<size_t>(n));
  VecX data(n);
  for (int i = 0; i < n; ++i) {
    const ClosestPoint cp = covered(i);
    auto& row = sparse[size_t(i)];
    for (int c = 0; c < 3; ++c) {
      const int v = body.F(cp.triangle, c);
      const double sum = body_weights.weight.row(v).sum();
      for (int k = 0; k < 4; ++k) {
        const double w = cp.bary[c] * body_weights.weight(v, k) / sum;
        if (!(w > 0)) continue;
        const auto [at, added] = column.emplace(body_weights.joint(v, k), int(joint_of.size()));
        if (added) joint_of.push_back(body_weights.joint(v, k));
        row.emplace_back(at->second, w);
      }
    }
    const double d = cp.distance, full = options.contact_m, none = std::max(options.free_m, full + 1e-9);
    const double x = std::clamp((none - d) / (none - full), 0.0, 1.0);
    data[i] = kFreeWeight + (kContactWeight - kFreeWeight) * x * x * (3 - 2 * x);
  }

  // (L + D) W = D W0: L the graph Laplacian of G's edges (unit weights), D the data weights.
  // An M-matrix: each row of W is a convex blend of the rows of W0, so the weights stay in
  // [0, 1] and sum to 1.
  const int nj = int(joint_of.size());
  std::vector<Eigen::Triplet<double>> trip;
  for (const auto& e : edges) {
    trip.emplace_back(e[0], e[1], -1.0);
    trip.emplace_back(e[1], e[0], -1.0);
    trip.emplace_back(e[0], e[0], 1.0);
    trip.emplace_back(e[1], e[1], 1.0);
  }
  // Data weights per unit of valence: a vertex weighs its own weights against the mean of its
  // neighbours', on a fine mesh as on a coarse one.
  VecX valence = VecX::Zero(n);
  for (const auto& e : edges) valence[e[0]] += 1, valence[e[1]] += 1;
  for (int i = 0; i < n; ++i) data[i] *= std::max(valence[i], 1.0);
  for (int i = 0; i < n; ++i) trip.emplace_back(i, i, data[i]);
  SparseMat A(n, n);
  A.setFromTriplets(trip.begin(), trip.end());
  Eigen::SimplicialLDLT<SparseMat> solver(A);
  if (solver.info() != Eigen::Success)
    throw Error(Status::solver_failed, "the skin weight system could not be factorized");
  // One joint at a time (a column each), so the module needs no dense multi-column solve.
  std::vector<VecX> W(static_cast<size_t>(nj), VecX::Zero(n));
  for (int i = 0; i < n; ++i)
    for (const auto& [c, w] : sparse[size_t(i)]) W[size_t(c)][i] += data[i] * w;
  for (auto& column : W) column = solver.solve(column).eval();

  // The four largest per vertex, normalised.
  SkinWeights out{MatX4i::Zero(n, 4), MatX4::Zero(n, 4)};
  std::vector<int> order(static_cast<size_t>(nj));
  for (int i = 0; i < n; ++i) {
    for (int c = 0; c < nj; ++c) order[size_t(c)] = c;
    const int keep = std::min(4, nj);
    std::partial_sort(order.begin(), order.begin() + keep, order.end(),
                      [&](int a, int b) { return W[size_t(a)][i] > W[size_t(b)][i]; });
    double sum = 0;
    for (int k = 0; k < keep; ++k) sum += std::max(W[size_t(order[size_t(k)])][i], 0.0);
    for (int k = 0; k < keep; ++k) {
      const double w = std::max(W[size_t(order[size_t(k)])][i], 0.0);
      if (!(w > 0)) continue;
      out.joint(i, k) = joint_of[size_t(order[size_t(k)])];
      out.weight(i, k) = w / sum;
    }
  }
  return out;
}

}  // namespace gf
