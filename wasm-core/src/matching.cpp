#include "matching.h"

#include <Eigen/SparseCholesky>
#include <cmath>

#include "laplacian.h"

namespace gf {

CurvatureFlow::CurvatureFlow(const TriMesh& shape, double step) : F_(shape.F) {
  const int n = int(shape.V.rows());
  if (shape.F.rows() > 0 && (shape.F.minCoeff() < 0 || shape.F.maxCoeff() >= n))
    throw Error(Status::invalid_argument, "garment face indices are out of range");
  if (!(step >= 0)) throw Error(Status::invalid_argument, "smoothing needs a step >= 0");
  if (n == 0 || shape.F.rows() == 0 || step == 0) return;
  double h = 0;
  const auto edges = mesh_edges(shape.F);
  for (const auto& e : edges) h += (shape.V.row(e[0]) - shape.V.row(e[1])).norm();
  h = edges.empty() ? 0 : h / double(edges.size());
  const double dt = step * h * h;
  const SparseMat C = cotangent_matrix(shape.V, shape.F);
  area_ = vertex_areas(shape.V, shape.F);
  SparseMat A = -dt * C;
  for (int i = 0; i < n; ++i) A.coeffRef(i, i) += std::max(area_[i], 1e-12 * h * h) + 1e-12;
  auto solver = std::make_unique<Eigen::SimplicialLDLT<SparseMat>>(A);
  if (solver->info() == Eigen::Success) solver_ = std::move(solver);
}

MatX3 CurvatureFlow::smoothed_normals(const MatX3& positions, int iterations) const {
  if (iterations < 0 || iterations > 1000)
    throw Error(Status::invalid_argument, "smoothing needs 0..1000 iterations");
  if (solver_ && positions.rows() != area_.size())
    throw Error(Status::invalid_argument, "smoothing needs the flow's vertex count");
  MatX3 V = positions;
  for (int it = 0; solver_ && it < iterations; ++it) {
    MatX3 next = solver_->solve(MatX3(area_.asDiagonal() * V));
    if (!next.allFinite()) break;   // keep the last good copy
    V = next;
  }
  return vertex_normals(V, F_);
}

MatchingPairs match_garment_to_body(const TriMesh& garment, const MatX3& garment_normals,
                                    const TriMesh& body, const MatX3& body_normals,
                                    const TriangleBvh& body_bvh, const VecX& region_t,
                                    double search_radius_m) {
  const int n = int(garment.V.rows());
  if (garment_normals.rows() != n)
    throw Error(Status::invalid_argument, "matching needs one garment normal per garment vertex");
  if (body_normals.rows() != body.V.rows())
    throw Error(Status::invalid_argument, "matching needs one body normal per body vertex");
  if (region_t.size() != 0 && region_t.size() != body.V.rows())
    throw Error(Status::invalid_argument,
                "the loading coefficients must have one value per body vertex");
  if (body_bvh.empty() || body_bvh.triangles().rows() != body.F.rows())
    throw Error(Status::invalid_argument, "matching needs a BVH built over the body's triangles");
  if (!(search_radius_m >= 0))
    throw Error(Status::invalid_argument, "the matching search radius must be >= 0");

  MatchingPairs out;
  out.point.resize(n, 3);
  out.triangle = VecXi::Constant(n, -1);
  out.bary = MatX3::Zero(n, 3);
  out.c = VecX::Zero(n);
  out.t = VecX::Zero(n);
  out.weight = VecX::Zero(n);

  // Eq. 6: among the body triangles near v, the closest point of each, scored by distance
  // times exp(|1 - n_H . n_G|). Since that factor is at least 1, no triangle farther than the
  // score of the plain closest point can win: that bounds the search exactly.
  std::vector<int> candidates;
  for (int i = 0; i < n; ++i) {
    const Vec3 v = garment.V.row(i);
    const Vec3 ng = garment_normals.row(i);
    const ClosestPoint c0 = body_bvh.closest(v, search_radius_m);
    if (c0.triangle < 0) {
      // Nothing within reach: a fashion region. Keep the plain closest point for reference.
      const ClosestPoint far = body_bvh.closest(v);
      out.point.row(i) = far.triangle >= 0 ? far.point.transpose() : v.transpose();
      out.bary.row(i) = far.bary.transpose();
      continue;
    }
    auto score = [&](const Vec3& p, int f, const Vec3& bary) {
      const double cosang = interpolated_normal(body.F, body_normals, f, bary).dot(ng);
      return (p - v).norm() * std::exp(std::abs(1.0 - cosang));
    };
    double best = score(c0.point, c0.triangle, c0.bary);
    int best_f = c0.triangle;
    Vec3 best_p = c0.point, best_b = c0.bary;
    body_bvh.triangles_near(v, std::min(search_radius_m, best), candidates);
    for (int f : candidates) {
      if (f == c0.triangle) continue;
      Vec3 q, bary;
      const double d2 = closest_point_on_triangle(v, body.V.row(body.F(f, 0)),
                                                  body.V.row(body.F(f, 1)),
                                                  body.V.row(body.F(f, 2)), q, bary);
      if (d2 >= best * best) continue;
      const double s = score(q, f, bary);
      if (s < best) best = s, best_f = f, best_p = q, best_b = bary;
    }
    out.triangle[i] = best_f;
    out.point.row(i) = best_p.transpose();
    out.bary.row(i) = best_b.transpose();
  }

  // Eq. 7: the part of p_i - v_i across the mean direction of the neighbours' pairs.
  const auto edges = mesh_edges(garment.F);
  MatX3 d = MatX3::Zero(n, 3);
  VecX count = VecX::Zero(n);
  const MatX3 r = out.point - garment.V;
  for (const auto& e : edges) {
    d.row(e[0]) += r.row(e[1]);
    d.row(e[1]) += r.row(e[0]);
    count[e[0]] += 1;
    count[e[1]] += 1;
  }
  for (int i = 0; i < n; ++i) {
    const Vec3 ri = r.row(i).transpose();
    const double len = count[i] > 0 ? (d.row(i) / count[i]).norm() : 0.0;
    if (len > 1e-12) {
      const Vec3 u = d.row(i).transpose().normalized();
      out.c[i] = (ri - ri.dot(u) * u).norm();
    } else {
      out.c[i] = ri.norm();
    }
  }
  set_loading_weights(out, body, region_t);
  return out;
}

void set_loading_weights(MatchingPairs& pairs, const TriMesh& body, const VecX& region_t) {
  if (region_t.size() != 0 && region_t.size() != body.V.rows())
    throw Error(Status::invalid_argument,
                "the loading coefficients must have one value per body vertex");
  const int n = int(pairs.triangle.size());
  pairs.t = VecX::Zero(n);
  pairs.weight = VecX::Zero(n);
  double sum_c = 0;
  int matched = 0;
  for (int i = 0; i < n; ++i) {
    const int f = pairs.triangle[i];
    if (f < 0) continue;
    sum_c += pairs.c[i], ++matched;
    if (region_t.size() != 0)
      for (int k = 0; k < 3; ++k) pairs.t[i] += pairs.bary(i, k) * region_t[body.F(f, k)];
  }
  // Eq. 8: lambda_i = t(p_i) exp(1 - c_i / mean c), for pairs that land in a loading region.
  const double mean_c = matched > 0 ? sum_c / matched : 0.0;
  for (int i = 0; i < n; ++i) {
    if (pairs.triangle[i] < 0 || !(pairs.t[i] > 0)) continue;
    pairs.weight[i] = pairs.t[i] * (mean_c > 1e-12 ? std::exp(1.0 - pairs.c[i] / mean_c) : std::exp(1.0));
  }
}

}  // namespace gf
