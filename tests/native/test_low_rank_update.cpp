// Solves with factors of K plus rank-one terms (Woodbury) against a factorization of the
// changed matrix itself.
#include <gtest/gtest.h>

#include <random>

#include "laplacian.h"
#include "low_rank_update.h"

namespace {

using gf::MatX3;
using gf::RankOneTerm;
using gf::SparseMat;

// A grid's graph Laplacian squared plus a small diagonal: the shape of the local adjustment's
// system (a two-ring stencil on a surface).
SparseMat grid_system(int side) {
  const int n = side * side;
  std::vector<Eigen::Triplet<double>> trip;
  for (int i = 0; i < side; ++i)
    for (int j = 0; j < side; ++j) {
      const int v = i * side + j;
      for (const auto& [di, dj] : {std::pair{1, 0}, std::pair{0, 1}}) {
        if (i + di >= side || j + dj >= side) continue;
        const int w = (i + di) * side + j + dj;
        trip.emplace_back(v, v, 1.0);
        trip.emplace_back(w, w, 1.0);
        trip.emplace_back(v, w, -1.0);
        trip.emplace_back(w, v, -1.0);
      }
    }
  SparseMat L(n, n);
  L.setFromTriplets(trip.begin(), trip.end());
  SparseMat K = SparseMat(L.transpose()) * L;
  for (int i = 0; i < n; ++i) K.coeffRef(i, i) += 0.1;
  return K;
}

SparseMat with_terms(SparseMat K, const std::vector<RankOneTerm>& terms) {
  for (const auto& t : terms)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b)
        if (t.vertex[a] >= 0 && t.vertex[b] >= 0)
          K.coeffRef(t.vertex[a], t.vertex[b]) += t.delta * t.weight[a] * t.weight[b];
  return K;
}

MatX3 direct(const SparseMat& K, const MatX3& B) {
  Eigen::SimplicialLDLT<SparseMat> ldlt(K);
  return ldlt.solve(B);
}

TEST(RankOneUpdatedSolver, MatchesAFactorizationOfTheChangedSystem) {
  const int side = 24;
  const SparseMat K = grid_system(side);
  const Eigen::SimplicialLDLT<SparseMat> factors(K);
  ASSERT_EQ(factors.info(), Eigen::Success);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> vertex(0, side * side - 2 - side);
  std::uniform_real_distribution<double> unit(0.05, 1.0);
  std::vector<RankOneTerm> terms;
  for (int k = 0; k < 30; ++k) {
    const int v = vertex(rng);
    if (k % 2) {   // a point on a triangle of the grid, as a cover constraint
      gf::Vec3 w(unit(rng), unit(rng), unit(rng));
      w /= w.sum();
      terms.push_back({Eigen::Vector3i(v, v + 1, v + side), w, 1e3 * unit(rng)});
    } else {       // one vertex, as a penetration constraint
      terms.push_back({Eigen::Vector3i(v, -1, -1), gf::Vec3(1, 0, 0), 10 * unit(rng)});
    }
  }
  MatX3 B = MatX3::Random(side * side, 3);
  gf::RankOneUpdatedSolver solver;
  solver.reset();
  EXPECT_EQ(solver.unknown_terms(terms), 30);
  MatX3 X;
  ASSERT_TRUE(solver.solve(factors, terms, B, X));
  const MatX3 expected = direct(with_terms(K, terms), B);
  EXPECT_LT((X - expected).norm(), 1e-8 * expected.norm());

  // The same w re-weighted, one of them removed again and one added twice: only the new w
  // is unknown, and the result is still exact.
  for (auto& t : terms) t.delta *= 4;
  terms[3].delta = 0;
  terms.push_back(terms[5]);
  terms.push_back({Eigen::Vector3i(3, -1, -1), gf::Vec3(1, 0, 0), 50.0});
  EXPECT_EQ(solver.unknown_terms(terms), 1);
  ASSERT_TRUE(solver.solve(factors, terms, B, X));
  const MatX3 expected2 = direct(with_terms(K, terms), B);
  EXPECT_LT((X - expected2).norm(), 1e-8 * expected2.norm());
  EXPECT_EQ(solver.kept_terms(), 31);
  solver.reset();
  EXPECT_EQ(solver.kept_terms(), 0);
}

TEST(RankOneUpdatedSolver, RemovingATermThatIsInTheFactorsIsExact) {
  const int side = 16;
  const RankOneTerm term{Eigen::Vector3i(40, 41, 56), gf::Vec3(0.2, 0.3, 0.5), 500.0};
  const SparseMat K = with_terms(grid_system(side), {term});
  const Eigen::SimplicialLDLT<SparseMat> factors(K);
  RankOneTerm removal = term;
  removal.delta = -term.delta;
  const MatX3 B = MatX3::Random(side * side, 3);
  gf::RankOneUpdatedSolver solver;
  MatX3 X;
  ASSERT_TRUE(solver.solve(factors, {removal}, B, X));
  const MatX3 expected = direct(grid_system(side), B);
  EXPECT_LT((X - expected).norm(), 1e-8 * expected.norm());
  // No terms: the factors' own solve.
  ASSERT_TRUE(solver.solve(factors, {}, B, X));
  EXPECT_LT((X - factors.solve(B)).norm(), 1e-12 * X.norm());
}

}  // namespace
