#include "low_rank_update.h"

#include <Eigen/LU>
#include <algorithm>
#include <utility>

namespace gf {

bool w_less(const RankOneTerm& a, const RankOneTerm& b) {
  for (int s = 0; s < 3; ++s) {
    if (a.vertex[s] != b.vertex[s]) return a.vertex[s] < b.vertex[s];
    if (a.weight[s] != b.weight[s]) return a.weight[s] < b.weight[s];
  }
  return false;
}

void RankOneUpdatedSolver::reset() {
  index_.clear();
  keys_.clear();
  z_.clear();
  gram_.resize(0, 0);
}

int RankOneUpdatedSolver::unknown_terms(const std::vector<RankOneTerm>& terms) const {
  int unknown = 0;
  for (const auto& t : terms) unknown += index_.count(t) == 0;
  return unknown;
}

// K = P^-1 L D L^T P^-T, so w_a^T K^-1 w_b = z_a^T D^-1 z_b with z = L^-1 P w. The pattern of z
// is the union of the elimination-tree paths from w's entries (a column's first entry is its
// parent): a tenth or so of the rows for a garment vertex.
int RankOneUpdatedSolver::column(const Eigen::SimplicialLDLT<SparseMat>& factors,
                                 const RankOneTerm& term) {
  const auto found = index_.find(term);
  if (found != index_.end()) return found->second;

  const SparseMat& L = factors.matrixL().nestedExpression();   // strictly lower, unit diagonal
  const auto& permuted = factors.permutationP().indices();
  const int n = int(L.rows());
  const int* start = L.outerIndexPtr();
  const int* row = L.innerIndexPtr();
  const double* value = L.valuePtr();
  auto parent = [&](int j) { return start[j] < start[j + 1] ? row[start[j]] : -1; };

  VecX& work = work_;
  std::vector<char>& seen = seen_;
  if (work.size() != n) work = VecX::Zero(n), seen.assign(size_t(n), 0);
  std::vector<int> reach;
  for (int s = 0; s < 3; ++s) {
    if (term.vertex[s] < 0) continue;
    const int p = permuted[term.vertex[s]];
    work[p] += term.weight[s];
    for (int j = p; j >= 0 && !seen[j]; j = parent(j)) {
      seen[j] = 1;
      reach.push_back(j);
    }
  }
  std::sort(reach.begin(), reach.end());   // children before parents
  for (int j : reach) {
    const double zj = work[j];
    if (zj != 0)
      for (int q = start[j]; q < start[j + 1]; ++q) work[row[q]] -= value[q] * zj;
  }
  // z stays in work (scaled by D^-1) for the dot products with the kept ones.
  const VecX& D = factors.vectorD();
  std::vector<std::pair<int, double>> z;
  z.reserve(reach.size());
  for (int j : reach) {
    if (work[j] != 0) z.emplace_back(j, work[j]);
    work[j] /= D[j];
  }
  const int k = int(z_.size());
  if (gram_.rows() <= k) gram_.conservativeResize(2 * k + 16, 2 * k + 16);
  z_.push_back(std::move(z));
  for (int b = 0; b <= k; ++b) {
    double dot = 0;
    for (const auto& [j, v] : z_[b]) dot += v * work[j];
    gram_(k, b) = gram_(b, k) = dot;
  }
  for (int j : reach) {
    work[j] = 0;
    seen[j] = 0;
  }
  keys_.push_back(term);
  index_.emplace(term, k);
  return k;
}

bool RankOneUpdatedSolver::solve(const Eigen::SimplicialLDLT<SparseMat>& factors,
                                 const std::vector<RankOneTerm>& terms, const MatX3& B, MatX3& X) {
  // Terms on the same w add up.
  std::vector<int> columns;
  std::vector<double> delta;
  {
    std::vector<int> slot;
    for (const auto& t : terms) {
      const int c = column(factors, t);
      if (c >= int(slot.size())) slot.resize(size_t(c) + 1, -1);
      if (slot[c] < 0) {
        slot[c] = int(columns.size());
        columns.push_back(c);
        delta.push_back(0.0);
      }
      delta[slot[c]] += t.delta;
    }
  }
  const MatX3 Y = factors.solve(B);
  // Woodbury: X = Y - K^-1 W c, (Delta^-1 + W^T K^-1 W) c = W^T Y.
  std::vector<int> used;
  for (size_t a = 0; a < columns.size(); ++a)
    if (delta[a] != 0) used.push_back(int(a));
  const int k = int(used.size());
  if (k == 0) {
    X = Y;
    return true;
  }
  Eigen::MatrixXd M(k, k), U = Eigen::MatrixXd::Zero(k, 3);
  for (int a = 0; a < k; ++a) {
    const int ca = columns[used[a]];
    for (int b = 0; b < k; ++b) M(a, b) = gram_(ca, columns[used[b]]);
    M(a, a) += 1.0 / delta[used[a]];
    const RankOneTerm& w = keys_[ca];
    for (int s = 0; s < 3; ++s)
      if (w.vertex[s] >= 0) U.row(a) += w.weight[s] * Y.row(w.vertex[s]);
  }
  // M is symmetric but indefinite where a term removes a constraint: LU, checked by its residual.
  const Eigen::PartialPivLU<Eigen::MatrixXd> lu(M);
  const Eigen::MatrixXd c = lu.solve(U);
  if (!c.allFinite() || !((M * c - U).norm() <= 1e-8 * (M.norm() * c.norm() + U.norm()))) return false;
  MatX3 R = MatX3::Zero(B.rows(), 3);
  for (int a = 0; a < k; ++a) {
    const RankOneTerm& w = keys_[columns[used[a]]];
    for (int s = 0; s < 3; ++s)
      if (w.vertex[s] >= 0) R.row(w.vertex[s]) += w.weight[s] * c.row(a);
  }
  X = Y - factors.solve(R);
  return true;
}

}  // namespace gf
