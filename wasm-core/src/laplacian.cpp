#include "laplacian.h"

#include <algorithm>

namespace gf {

int sparse_entry(const SparseMat& A, int row, int col) {
  const int* inner = A.innerIndexPtr();
  const int* begin = inner + A.outerIndexPtr()[col];
  const int* end = inner + A.outerIndexPtr()[col + 1];
  const int* at = std::lower_bound(begin, end, row);
  return at != end && *at == row ? int(at - inner) : -1;
}

SparseMat uniform_laplacian(int n, const std::vector<Eigen::Vector2i>& edges) {
  std::vector<int> degree(n, 0);
  for (const auto& e : edges) {
    ++degree[e[0]];
    ++degree[e[1]];
  }
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(n + 2 * edges.size());
  for (int i = 0; i < n; ++i) trip.emplace_back(i, i, 1.0);
  for (const auto& e : edges) {
    trip.emplace_back(e[0], e[1], -1.0 / degree[e[0]]);
    trip.emplace_back(e[1], e[0], -1.0 / degree[e[1]]);
  }
  SparseMat L(n, n);
  L.setFromTriplets(trip.begin(), trip.end());
  return L;
}

SparseMat cotangent_matrix(const MatX3& V, const MatX3i& F) {
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(F.rows() * 12);
  for (int f = 0; f < F.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int i = F(f, k), j = F(f, (k + 1) % 3), o = F(f, (k + 2) % 3);
      const Vec3 a = V.row(i) - V.row(o), b = V.row(j) - V.row(o);
      const double sin_ab = a.cross(b).norm();
      if (sin_ab < 1e-20) continue;
      // Clamp: keeps the weight positive (and bounded) on obtuse or sliver triangles.
      const double w = 0.5 * std::clamp(a.dot(b) / sin_ab, 1e-3, 1e3);
      trip.emplace_back(i, j, w);
      trip.emplace_back(j, i, w);
      trip.emplace_back(i, i, -w);
      trip.emplace_back(j, j, -w);
    }
  }
  SparseMat C(V.rows(), V.rows());
  C.setFromTriplets(trip.begin(), trip.end());
  return C;
}

}  // namespace gf
