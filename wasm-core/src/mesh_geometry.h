// Plain facts of a triangle (or tet) mesh that every stage reads: its edges, its vertices'
// areas and normals, a normal interpolated inside a triangle.
#pragma once
#include <vector>

#include "types.h"

namespace gf {

// Unique undirected edges (i < j) of a triangle mesh F or a tet mesh T.
std::vector<Eigen::Vector2i> mesh_edges(const MatX3i& F);
std::vector<Eigen::Vector2i> tet_edges(const MatX4i& T);

// Per-vertex Voronoi-ish area (one third of incident triangle areas), for normalising C.
VecX vertex_areas(const MatX3& V, const MatX3i& F);

// Area-weighted vertex normals (unit length; zero for isolated vertices).
MatX3 vertex_normals(const MatX3& V, const MatX3i& F);

// Vertex normals N interpolated (Phong) at barycentrics of triangle f, unit length (zero where
// they cancel).
Vec3 interpolated_normal(const MatX3i& F, const MatX3& N, int f, const Vec3& bary);

}  // namespace gf
