// Garment skeleton (paper §4.1): embedding joints by casting lines along the view direction,
// repositioning free joints from adjacent constrained ones, and an automatic initial skeleton.
#pragma once
#include "bvh.h"
#include "types.h"

namespace gf {

struct Embedding {
  Skeleton skeleton;                 // the embedded garment skeleton (heads and tails moved)
  std::vector<bool> constrained;     // per joint: its line hit the garment
};

// @param[in] garment_bvh  BVH over the garment G
// @param[in] guess        garment skeleton as placed by the user (a copy of body_skeleton whose
//                         joints were dragged); same joints and parents as body_skeleton
// @param[in] body_skeleton S_H, the skeleton the copy came from (for free joints, §4.1)
// @param[in] view_dir     view direction of the embedding lines
Embedding embed_skeleton(const TriangleBvh& garment_bvh, const Skeleton& guess,
                         const Skeleton& body_skeleton, const Vec3& view_dir);

// Automatic garment skeleton: scales and places a copy of body_skeleton to the garment's
// extent, then embeds it from the front view (-Z). Good when the garment's pose is close to
// the body's.
Embedding auto_garment_skeleton(const TriMesh& garment, const TriangleBvh& garment_bvh,
                                const Skeleton& body_skeleton);

}  // namespace gf
