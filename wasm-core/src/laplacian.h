// Discrete Laplacians used by both deformation stages (paper §3.2, Eq. 3), over the sparse
// matrix type they share. The mesh facts they are built from: mesh_geometry.h.
#pragma once
#include <Eigen/Sparse>

#include "mesh_geometry.h"
#include "types.h"

namespace gf {

using SparseMat = Eigen::SparseMatrix<double>;

// Index in A's values of entry (row, col), -1 when A does not store it (compressed A).
int sparse_entry(const SparseMat& A, int row, int col);

// Uniform graph Laplacian L = I - W with w_ij = 1/n_i (Eq. 3, used on the tet mesh).
// @param[in] n       vertex count
// @param[in] edges   unique undirected edges
SparseMat uniform_laplacian(int n, const std::vector<Eigen::Vector2i>& edges);

// Symmetric cotangent weight matrix C (#V by #V), C_ij = (cot a_ij + cot b_ij) / 2 for edges,
// C_ii = -sum_j C_ij: negative semi-definite, like libigl's cotmatrix. Weights are clamped to
// stay positive so that obtuse triangles of coarse garments cannot make the system indefinite.
// vertex_areas (mesh_geometry.h) normalises it.
SparseMat cotangent_matrix(const MatX3& V, const MatX3i& F);

}  // namespace gf
