// The garment's own skeleton, found from the garment alone: the target body's joints placed in
// the body the garment was made for (its height, the centre of its torso, and the axes of its
// sleeves and legs in whatever pose they were modelled), with a confidence per joint.
#pragma once
#include "bvh.h"
#include "skeleton_embed.h"
#include "types.h"

namespace gf {

// Found from a garment and the target body's skeleton (and optionally its inside test):
// 0. with the inside test, the pose first: the limbs fitted (step 2) on the body's own
//    skeleton, legs loosely; where both thighs point forwards (a seated garment), the torso's
//    lean and the body's height are fitted against the garment posed so (skeleton_pose.h),
//    and steps 1-3 start from the scaled skeleton in that pose;
// 1. the torso: auto_garment_skeleton (height of the body it was made on, centred in its
//    horizontal sections, embedded from the front);
// 2. the limbs: each arm and leg chain (found from the skeleton's shape: feet lowest, hands
//    most lateral) is split into straight segments at its bends; segment by segment from the
//    shoulder or hip, the segment's direction is searched (up to 90 degrees from where it
//    was) so that points along it lie at the centre of the tube of cloth around them
//    (the cloth met by lines across the segment), and the rest of the limb turns with it.
//    A segment in no tube (beyond a short sleeve), or in a tube both legs share (a skirt),
//    keeps its direction;
// 3. the confidence of each joint: the fraction of lines across its bone that meet cloth on
//    both sides (1: the garment surrounds it; 0: no cloth around it, like a wrist past a
//    short sleeve). Embedding::constrained is confidence >= 0.5.
// \note Throws Error(no_overlap) naming what is missing when the garment surrounds no joint of
//       the torso or legs (a hat, a scarf), Error(degenerate_input) for an empty garment and
//       Error(invalid_argument) for a malformed skeleton.
Embedding find_garment_skeleton(const TriMesh& garment, const TriangleBvh& garment_bvh,
                                const Skeleton& body_skeleton,
                                const InsideTest* body_inside = nullptr);

// Confidence of each bone's head (see find_garment_skeleton, step 3).
std::vector<double> joint_confidence(const TriangleBvh& garment_bvh, const Skeleton& skeleton);


}  // namespace gf
