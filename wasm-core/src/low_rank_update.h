// Solving with a factorized system after rank-one changes (Woodbury identity).
//
// The penetration passes of the local adjustment change their system only by the constraints
// they add or re-weight; after the first passes, few. Those passes solve with the factors they
// already have instead of factorizing again: same result, a fraction of the time.
#pragma once

#include <Eigen/SparseCholesky>
#include <map>
#include <vector>

#include "laplacian.h"
#include "types.h"

namespace gf {

// delta w w^T, w with at most three entries (a constraint on a point of a garment triangle).
struct RankOneTerm {
  Eigen::Vector3i vertex;  // unused slots: -1
  Vec3 weight;
  double delta;
};

// An order of the w (vertices, then weights; delta aside), to sort and merge terms by their w.
bool w_less(const RankOneTerm& a, const RankOneTerm& b);
inline bool same_w(const RankOneTerm& a, const RankOneTerm& b) {
  return a.vertex == b.vertex && a.weight == b.weight;
}

// Solves (K + sum_a delta_a w_a w_a^T) X = B with the factors of K: two solves with K, a sparse
// forward solve per distinct w (along K's elimination tree) and a dense system of their count.
// What depends on the w alone is kept for the next solve with the same factors, so a pass that
// only re-weights the terms of the last one costs the two solves.
class RankOneUpdatedSolver {
 public:
  // The factors changed: forget what was kept for the old ones.
  void reset();

  // Terms whose w are not kept yet, of `terms`: what a solve() would add.
  int unknown_terms(const std::vector<RankOneTerm>& terms) const;
  int kept_terms() const { return int(z_.size()); }   // kept since reset()

  // X = (K + sum terms)^-1 B. False, X unset, when the terms' system is singular (factorize
  // the new K instead).
  bool solve(const Eigen::SimplicialLDLT<SparseMat>& factors, const std::vector<RankOneTerm>& terms,
             const MatX3& B, MatX3& X);

 private:
  struct WLess {
    bool operator()(const RankOneTerm& a, const RankOneTerm& b) const { return w_less(a, b); }
  };
  // Index of w in the kept ones, added if new.
  int column(const Eigen::SimplicialLDLT<SparseMat>& factors, const RankOneTerm& term);

  std::map<RankOneTerm, int, WLess> index_;   // kept w (their delta unused) -> column
  std::vector<RankOneTerm> keys_;
  std::vector<std::vector<std::pair<int, double>>> z_;   // L^-1 P w, sparse, by column
  Eigen::MatrixXd gram_;   // w_a^T K^-1 w_b of the kept w (top left block; room to grow)
  VecX work_;               // zero between uses
  std::vector<char> seen_;
};

}  // namespace gf
