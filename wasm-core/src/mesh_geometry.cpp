#include "mesh_geometry.h"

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
