// Garment skeleton (paper §4.1): embedding joints by casting lines along the view direction,
// repositioning free joints from adjacent constrained ones, and an automatic initial skeleton.
#pragma once
#include "inside_test.h"
#include "types.h"

namespace gf {

struct Embedding {
  Skeleton skeleton;                 // the embedded garment skeleton (heads and tails moved)
  std::vector<bool> constrained;     // per joint: its line hit the garment
  // Per joint (bone head), 0..1: how surely the garment surrounds it (garment_skeleton.h);
  // empty when not measured (a skeleton given or dragged by hand).
  std::vector<double> confidence;
};

struct EmbedOptions {
  // §4.1 moves a constrained joint to the mean of its line's hits. With keep_inside_depth, a
  // joint that already lies between two hits (inside G along its line) keeps its depth: right
  // when the guess comes from a body like the garment's (automatic skeleton), where mid-depth
  // would push spine joints several cm forward.
  bool keep_inside_depth = false;
  // With require_inside, a joint is constrained only if it lies between two hits; a joint with
  // hits on one side only (a wrist in front of a cuff) is free and follows its neighbours.
  bool require_inside = false;
};

// \note Joints are bone heads; heads within 1 mm of each other (in guess and in body_skeleton)
//       are one joint. A line that passes between hits uses the nearest hit on each side (the
//       layer around the joint); a line with hits on one side only uses the mean of all hits.
//       Free joints are placed in waves from the constrained ones (§4.1 formula); a joint with
//       no usable second neighbour follows its constrained neighbour by translation.
// @param[in] garment_bvh  BVH over the garment G
// @param[in] guess        garment skeleton as placed by the user (a copy of body_skeleton whose
//                         joints were dragged); same joints and parents as body_skeleton
// @param[in] body_skeleton S_H, the skeleton the copy came from (for free joints, §4.1)
// @param[in] view_dir     view direction of the embedding lines
// Throws Error(no_overlap) when no joint's line hits the garment, Error(invalid_argument) for
// mismatched skeletons, bad parents, non-finite positions or a zero view direction.
Embedding embed_skeleton(const TriangleBvh& garment_bvh, const Skeleton& guess,
                         const Skeleton& body_skeleton, const Vec3& view_dir,
                         const EmbedOptions& options = {});

// Automatic garment skeleton: scales and places a copy of body_skeleton to the garment's
// extent, then embeds it from the front view (-Z). Good when the garment's pose is close to
// the body's.
// \note With the body (body_inside), the copy is first scaled about the feet to the height of
//       the body the garment was made on: the scale in [0.75, 1.3] at which the body, so
//       scaled (and at its best girth), best fills G (garment vertices close outside it, none
//       inside), kept when it fits clearly better and differs by more than 4 %. Then a
//       uniform scale about the feet (the lowest joint) and a sideways shift are fitted (a
//       few robust iterations, bounded to +-15 % and +-5 cm) so that the joints whose
//       front-view line passes through G move to the centre of G's horizontal cross-section
//       around them. That fit is kept only when those joints are clearly off-centre (> 2 cm
//       rms) and it halves that. The embedding then keeps the depth of joints that lie inside
//       G, and only those are constrained. With fit_scale false, only the sideways shift is
//       fitted (the caller has already scaled the copy to the garment's body).
Embedding auto_garment_skeleton(const TriMesh& garment, const TriangleBvh& garment_bvh,
                                const Skeleton& body_skeleton,
                                const InsideTest* body_inside = nullptr, bool fit_scale = true);

// Height scale about the point `feet` of the body the garment was made on, relative to this
// body (see auto_garment_skeleton); 1 when no other height clearly fits better.
double garment_body_height(const TriMesh& garment, const InsideTest& body_inside, const Vec3& feet);

}  // namespace gf
