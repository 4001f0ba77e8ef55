#include "conjugate_gradients.h"

#include <algorithm>
#include <cmath>

namespace gf {

// Jacobi-preconditioned conjugate gradients for A x = b, run on the three coordinate columns in
// lockstep so that one sparse product per iteration serves all three. x holds the starting
// guess; it stops at `tolerance` or after max_iterations. Returns the iterations; *error = the largest relative residual |r_j| / |b_j|.
int conjugate_gradients(const SparseMat& A, const VecX& inverse_diagonal, const MatX3& b,
                        MatX3& x, double* error, double tolerance, int max_iterations) {
  const int n = int(b.rows());
  Eigen::Array3d b_norm2 = b.colwise().squaredNorm().transpose().array().max(1e-300);
  MatX3 r = b - A * x;
  MatX3 z = inverse_diagonal.asDiagonal() * r;
  MatX3 p = z;
  MatX3 Ap(n, 3);
  Eigen::Array3d rz = Eigen::Array3d::Zero(), rr = Eigen::Array3d::Zero();
  for (int i = 0; i < n; ++i)
    for (int c = 0; c < 3; ++c) rz[c] += r(i, c) * z(i, c), rr[c] += r(i, c) * r(i, c);
  *error = std::sqrt((rr / b_norm2).maxCoeff());
  int it = 0;
  // A is symmetric: row i of A p gathers from column i (one write per row, three columns at a
  // time): align solve 48 -> 39 ms on the demo against Eigen's generic sparse times row-major.
  const int* start = A.outerIndexPtr();
  const int* inner = A.innerIndexPtr();
  const double* value = A.valuePtr();
  while (*error > tolerance && it < max_iterations) {
    for (int i = 0; i < n; ++i) {
      double s0 = 0, s1 = 0, s2 = 0;
      for (int q = start[i]; q < start[i + 1]; ++q) {
        const double* pj = p.data() + 3 * inner[q];
        s0 += value[q] * pj[0], s1 += value[q] * pj[1], s2 += value[q] * pj[2];
      }
      Ap(i, 0) = s0, Ap(i, 1) = s1, Ap(i, 2) = s2;
    }
    Eigen::Array3d pAp = Eigen::Array3d::Zero();
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) pAp[c] += p(i, c) * Ap(i, c);
    const Eigen::Array3d alpha = (pAp > 0).select(rz / pAp, 0.0);
    // One pass: x += alpha p, r -= alpha Ap, z = D^-1 r, and the new dot products.
    Eigen::Array3d rz_next = Eigen::Array3d::Zero();
    rr.setZero();
    for (int i = 0; i < n; ++i) {
      const double d = inverse_diagonal[i];
      for (int c = 0; c < 3; ++c) {
        x(i, c) += alpha[c] * p(i, c);
        const double ri = r(i, c) -= alpha[c] * Ap(i, c);
        z(i, c) = d * ri;
        rz_next[c] += ri * z(i, c);
        rr[c] += ri * ri;
      }
    }
    const Eigen::Array3d beta = (rz > 0).select(rz_next / rz, 0.0);
    rz = rz_next;
    for (int i = 0; i < n; ++i)
      for (int c = 0; c < 3; ++c) p(i, c) = z(i, c) + beta[c] * p(i, c);
    ++it;
    *error = std::sqrt((rr / b_norm2).maxCoeff());
  }
  return it;
}

}  // namespace gf
