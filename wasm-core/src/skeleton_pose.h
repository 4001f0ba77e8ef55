// The pose of a skeleton found in a garment (its limbs turned into the garment's sleeves and
// legs), as a map between the garment's space and the body at rest: a point of the garment is
// taken back to rest through its nearest bone. It lets the body at rest be measured against a
// garment modelled in another pose (seated, walking, arms raised), e.g. to find its height.
#pragma once
#include <vector>

#include "types.h"

namespace gf {

class SkeletonPose {
 public:
  SkeletonPose() = default;
  // rest and posed: the same bones (parents first); posed is rest with bones turned about
  // their heads (and heads shifted a little). Bones shorter than 2 cm take their parent's turn.
  // With turns_only, the shifts of all but the root bones are dropped: the pose on another
  // skeleton (on()) then keeps that skeleton's bone lengths and proportions.
  SkeletonPose(const Skeleton& rest, const Skeleton& posed, bool turns_only = false);

  // The same pose on the rest skeleton moved by any map (scaled to another height, its legs
  // lengthened): each bone turned as in this pose, hung from its posed parent.
  SkeletonPose on(const Skeleton& moved_rest) const;

  // The rest point of a posed point: moved rigidly with its nearest posed bone back to rest.
  Vec3 to_rest(const Vec3& p) const;

  const Skeleton& posed() const { return posed_; }

 private:
  Skeleton rest_, posed_;
  std::vector<Eigen::Matrix3d> turn_;   // per bone: rest direction -> posed direction
  std::vector<Vec3> shift_;             // per bone: posed head minus where its parent put it
  std::vector<int> long_bones_;         // bones long enough to map points through
};

}  // namespace gf
