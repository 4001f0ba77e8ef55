// The legs of the body a pair of trousers was made for, measured from the trousers' crotch: the
// fill fit of garment_proportions.h scales the body by at most 0.75..1.3 and, on a body far from
// the garment's own (a short-legged avatar), may put its torso inside the trouser legs; the
// crotch says directly how long the legs inside them were.
#pragma once
#include "bvh.h"
#include "garment_proportions.h"
#include "inside_test.h"
#include "types.h"

namespace gf {

// Where a garment or a body parts into two legs, on its midline x = mid_x.
struct Crotch {
  bool found = false;
  double y = 0;          // the lowest height at which the midline still meets the surface
  double half_gap = 0;   // half the distance between the two legs' centres just below it
  bool centred = false;  // both legs crossed through there (else half_gap is to an inner wall)
};

// The crotch of a surface: scanning down from `top`, the first height at which a line along z
// through the midline meets nothing, with a leg on either side of it 2 cm lower (a shirt open
// at the front still meets its back there; a skirt or a dress has none: its midline meets
// cloth down to the hem, then nothing on either side; nor a top, whose sleeves, if any, lie
// far out from the midline).
// @param[in] bottom  the scan stops here (not found)
Crotch find_crotch(const TriangleBvh& surface, double mid_x, double top, double bottom);

// Heights of a body's joints at rest (means over its two sides).
struct JointHeights {
  double hips = 0;       // the legs' roots (its crotch is looked for below)
  double ankles = 0;
  double shoulders = 0;  // the arms' roots
};

// `fitted` with its legs (and widths) measured from the crotches, for a garment with two legs
// on a body with two legs: legs = garment crotch / body crotch heights above the feet (in
// [0.5, 2.5]), width = the legs' spacing ratio (in [0.6, 1.6]; 1 where a leg is not crossed
// through). Unchanged unless the measured legs differ from fitted.legs by more than 10 %: near
// the body's own proportions the fill fit is the finer measure (the cloth's crotch hangs a
// little below the body's). Where the hems would then lie below the body's ankles (over its
// feet), the legs take the span from the crotch down to the ankles onto the one from the
// crotch down to the hems instead (feet.y becomes the height they scale about). A garment that
// covers the torso too (over 30 % of its vertices 0.3 m above its crotch: overalls, a
// jumpsuit) keeps its shoulders where the fill fit put them: the torso shrinks (to 0.6 at
// least, else `fitted` is kept) or grows to span the new hips to them.
// @param[in] mid_x  the body's midline (the garment's is its bounding box's)
BodyProportions trouser_legs(const TriMesh& garment, const TriangleBvh& garment_bvh,
                             const InsideTest& body_inside, double mid_x,
                             const JointHeights& joints, const BodyProportions& fitted);

}  // namespace gf
