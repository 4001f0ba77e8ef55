// Multi-piece garments (paper §6): pieces are welded at coincident boundary vertices before
// fitting and split back afterwards, so seams stay closed.
#pragma once
#include "types.h"

namespace gf {

struct Welded {
  TriMesh mesh;             // welded garment
  VecXi to_welded;          // input vertex -> welded vertex
  int seams = 0;            // vertices merged: input vertex count - welded vertex count
  VecXi face_to_welded;     // input face -> welded face, -1 for a face that became degenerate
};

// Merges boundary vertices (on an edge with one face), of the same piece or of different
// ones, that lie closer than tolerance_m, transitively (union-find over a hash grid of cell
// tolerance_m). A merged vertex sits at the mean of its inputs; welded vertices keep the order
// of their first input vertex. Faces are remapped; those that lose a corner are dropped.
// \note Throws invalid_argument for a non-positive tolerance, non-finite positions or face
// indices out of range.
Welded weld_boundaries(const TriMesh& garment, double tolerance_m = 1e-5);
// Input-order positions from welded positions (merged vertices get the same position).
// @param[in] welded_positions  welded.mesh.V.rows() by 3
MatX3 unweld(const Welded& welded, const MatX3& welded_positions);

}  // namespace gf
