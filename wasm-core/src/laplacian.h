// Discrete Laplacians used by both deformation stages (paper §3.2, Eq. 3).
#pragma once
#include <Eigen/Sparse>
#include "types.h"

namespace gf {

using SparseMat = Eigen::SparseMatrix<double>;

// Unique undirected edges (i < j) of a triangle mesh F or a tet mesh T.
std::vector<Eigen::Vector2i> mesh_edges(const MatX3i& F);
std::vector<Eigen::Vector2i> tet_edges(const MatX4i& T);

// Index in A's values of entry (row, col), -1 when A does not store it (compressed A).
int sparse_entry(const SparseMat& A, int row, int col);

// Uniform graph Laplacian L = I - W with w_ij = 1/n_i (Eq. 3, used on the tet mesh).
// @param[in] n       vertex count
// @param[in] edges   unique undirected edges
SparseMat uniform_laplacian(int n, const std::vector<Eigen::Vector2i>& edges);

// Symmetric cotangent weight matrix C (#V by #V), C_ij = (cot a_ij + cot b_ij) / 2 for edges,
// C_ii = -sum_j C_ij: negative semi-definite, like libigl's cotmatrix. Weights are clamped to
// stay positive so that obtuse triangles of coarse garments cannot make the system indefinite.
SparseMat cotangent_matrix(const MatX3& V, const MatX3i& F);

// Per-vertex Voronoi-ish area (one third of incident triangle areas), for normalising C.
VecX vertex_areas(const MatX3& V, const MatX3i& F);

// Area-weighted vertex normals (unit length; zero for isolated vertices).
MatX3 vertex_normals(const MatX3& V, const MatX3i& F);

// Vertex normals N interpolated (Phong) at barycentrics of triangle f, unit length (zero where
// they cancel).
Vec3 interpolated_normal(const MatX3i& F, const MatX3& N, int f, const Vec3& bary);

}  // namespace gf
