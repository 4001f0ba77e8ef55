// The constraint the surface solve takes from every source: loading pairs and penetration
// fixes (local_adjust.h), girth targets (girth.h).
#pragma once
#include "types.h"

namespace gf {

// A soft position constraint on a point of G given by barycentric weights on up to 3 vertices
// (a vertex: one weight 1; a point on an edge or triangle: 2 or 3 weights).
struct SurfaceConstraint {
  Eigen::Vector3i vertex;   // unused slots: -1
  Vec3 weight;
  Vec3 target;
  double lambda;
};

}  // namespace gf
