#include "laplacian.h"

#include <algorithm>

namespace gf {

namespace {
std::vector<Eigen::Vector2i> unique_edges(std::vector<Eigen::Vector2i> e) {
  for (auto& x : e)
    if (x[0] > x[1]) std::swap(x[0], x[1]);
  std::sort(e.begin(), e.end(), [](const Eigen::Vector2i& a, const Eigen::Vector2i& b) {
    return a[0] != b[0] ? a[0] < b[0] : a[1] < b[1];
  });
  e.erase(std::unique(e.begin(), e.end()), e.end());
  return e;
}
}  // namespace

std::vector<Eigen::Vector2i> mesh_edges(const MatX3i& F) {
  std::vector<Eigen::Vector2i> e;
  e.reserve(F.rows() * 3);
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) e.emplace_back(F(f, k), F(f, (k + 1) % 3));
  return unique_edges(std::move(e));
}

std::vector<Eigen::Vector2i> tet_edges(const MatX4i& T) {
  std::vector<Eigen::Vector2i> e;
  e.reserve(T.rows() * 6);
  for (int t = 0; t < T.rows(); ++t)
    for (int a = 0; a < 4; ++a)
      for (int b = a + 1; b < 4; ++b) e.emplace_back(T(t, a), T(t, b));
  return unique_edges(std::move(e));
}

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

VecX vertex_areas(const MatX3& V, const MatX3i& F) {
  VecX A = VecX::Zero(V.rows());
  for (int f = 0; f < F.rows(); ++f) {
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const double area = 0.5 * (b - a).cross(c - a).norm();
    for (int k = 0; k < 3; ++k) A[F(f, k)] += area / 3.0;
  }
  return A;
}

MatX3 vertex_normals(const MatX3& V, const MatX3i& F) {
  MatX3 N = MatX3::Zero(V.rows(), 3);
  for (int f = 0; f < F.rows(); ++f) {
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Vec3 n = (b - a).cross(c - a);  // length = 2 * area: area weighting
    for (int k = 0; k < 3; ++k) N.row(F(f, k)) += n.transpose();
  }
  for (int i = 0; i < N.rows(); ++i) {
    const double l = N.row(i).norm();
    if (l > 0) N.row(i) /= l;
  }
  return N;
}

Vec3 interpolated_normal(const MatX3i& F, const MatX3& N, int f, const Vec3& bary) {
  Vec3 n = Vec3::Zero();
  for (int k = 0; k < 3; ++k) n += bary[k] * N.row(F(f, k)).transpose();
  const double len = n.norm();
  return len > 0 ? Vec3(n / len) : n;
}

}  // namespace gf
