// A sparse symmetric positive definite solve by conjugate gradients, for the alignment's
// rotated-edges system (skeleton_deform.cpp), which is well conditioned enough for it.
#pragma once
#include "laplacian.h"
#include "types.h"

namespace gf {

// Jacobi-preconditioned conjugate gradients for A x = b, run on the three coordinate columns in
// lockstep so that one sparse product per iteration serves all three. x holds the starting
// guess; it stops at `tolerance` or after max_iterations. Returns the iterations; *error = the largest relative residual |r_j| / |b_j|.
int conjugate_gradients(const SparseMat& A, const VecX& inverse_diagonal, const MatX3& b,
                        MatX3& x, double* error, double tolerance, int max_iterations);

}  // namespace gf
