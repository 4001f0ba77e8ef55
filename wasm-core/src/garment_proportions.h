// The proportions of the body a garment was made for: the target body at rest, scaled about its
// feet along its height with one scale for the legs and another for the torso above the hips
// (bodies differ in leg to torso ratio, not only in height), fitted so that it fills the garment.
#pragma once
#include "inside_test.h"
#include "skeleton_pose.h"
#include "types.h"

namespace gf {

// y' = feet.y + legs (y - feet.y) below the hips, hips' + torso (y - hips.y) above them; x and z
// scale by `width` about the feet (the one height scale: a longer torso need not be wider).
struct BodyProportions {
  double legs = 1;    // scale of the height from the feet up to the hips
  double torso = 1;   // scale of the height above the hips
  double width = 1;   // scale of widths and depths
  Vec3 feet = Vec3::Zero();
  double hips_y = 0;  // height of the hip joints on the body at rest

  Vec3 apply(const Vec3& p) const;
  // The body point that apply() takes to p.
  Vec3 invert(const Vec3& p) const;
};

// The pose a garment was modelled in (limbs found in its tubes, on the body's skeleton at
// rest): the body is measured against the garment posed so (skeleton_pose.h), not standing.
struct GarmentPose {
  const Skeleton* rest = nullptr;       // the body's skeleton at rest
  const SkeletonPose* pose = nullptr;   // that skeleton as found in the garment
};

// Height scale about `feet` of the body the garment was made for, relative to this body, with
// the body posed as the garment is: the scale in [0.75, 1.3] at which the body (at its best
// girth across) best fills the garment; 1 unless another fits clearly better and differs by
// more than 4 % (the spread on garments against the body they were made on).
double fit_body_height(const TriMesh& garment, const InsideTest& body_inside, const Vec3& feet,
                       double hips_y, const GarmentPose& pose);

// How well the body, posed as `pose` at its own height (and at its best girth across), fills
// the garment: the mean clamped distance of the garment to it, cloth inside counted 3 times.
// `girth`: where the search for the best girth starts (a scan when <= 0); set to the best.
double posed_fill_cost(const TriMesh& garment, const InsideTest& body_inside, const Vec3& feet,
                       double hips_y, const GarmentPose& pose, double& girth);

// Fits BodyProportions (each scale in [0.75, 1.3]) to the garment: the scaled body (at its best
// girth across, a nuisance: garments are loose or tight) with the garment's vertices close
// outside it and none inside. Starts from one height scale for both (start_scale) and keeps the
// two scales only when they fit clearly better than it.
// @param[in] feet    the body's feet: mean x and z of its joints, y of the lowest
// @param[in] hips_y  height of the body's hip joints (the top of the legs)
// @param[in] pose    the pose the garment was modelled in; none: the body stands at rest
BodyProportions fit_body_proportions(const TriMesh& garment, const InsideTest& body_inside,
                                     const Vec3& feet, double hips_y, double start_scale,
                                     const GarmentPose& pose = {});

// The skeleton with every head and tail moved by proportions.apply.
Skeleton scale_skeleton(const Skeleton& s, const BodyProportions& proportions);

}  // namespace gf
