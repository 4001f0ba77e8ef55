// Loading regions (paper §5.1): a coefficient t in [0,1] per body vertex, 1 at a region's
// centre, 0 on its border and outside. Defaults for any rigged body come from its skeleton.
#pragma once
#include "bvh.h"

namespace gf {

struct LoadingRegion {
  std::string name;        // "shoulders", "upper_back", "waist", "hips"
  VecX t;                  // per body vertex
  std::vector<int> vertices;   // body vertices of the region (t > 0 on each; t reaches 0 on
                               // the border, midway to the vertices outside)
};

// Default regions computed from the skeleton (joint names where recognisable, MakeHuman,
// Mixamo and similar, else the skeleton's geometry): shoulders and upper back around the
// shoulder joints, a waist band, the hips. Smooth from 1 at a centre to 0 at the border.
// Only the torso carries them: each body vertex belongs to the limb (torso, head, an arm, a
// leg) of its nearest bone that it faces away from and sees through the body's inside.
// Levels are along the torso axis (hip-joint midpoint to neck base) and scale with its
// length: shoulders = upward-facing surface from 2 cm below the shoulder level (17% of the
// torso below the neck base) to 3 cm above the neck base, out to 4 cm past the shoulder
// joints; upper_back = the torso band from 10 to 2 cm below the shoulder level, front and
// back; waist = +-3 cm around the narrowest torso section between 15% and 43% of the torso;
// hips = +-4 cm around 5 cm below the hip joints (on the thighs measured along the thigh).
// Works for any vertex order, pose (levels follow the torso axis) and resolution.
// \note Throws invalid_argument for malformed input and degenerate_input when the skeleton
//       has no recognisable hips, neck and shoulders.
// `body_bvh`: a BVH of `body` to reuse (built here when null).
std::vector<LoadingRegion> default_loading_regions(const TriMesh& body, const Skeleton& skeleton,
                                                   const TriangleBvh* body_bvh = nullptr);

// Per-vertex maximum over regions.
VecX combine_regions(const std::vector<LoadingRegion>& regions, int body_vertex_count);

}  // namespace gf
