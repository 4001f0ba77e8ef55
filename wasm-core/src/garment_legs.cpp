#include "garment_legs.h"

#include <algorithm>
#include <cmath>
#include <vector>

namespace gf {

namespace {

constexpr double kStep_m = 0.005;     // the scan's step down the midline
constexpr double kBelow_m = 0.02;     // the legs are looked for this far below the crotch
constexpr double kMaxInseam_m = 0.1;  // the legs' inner walls lie this close to the midline
constexpr double kMinLegs_m = 0.05;   // a body crotch this close to its feet is no leg
constexpr double kMinLegs = 0.5, kMaxLegs = 2.5;     // the deform compresses legs to 1/2
constexpr double kMinWidth = 0.6, kMaxWidth = 1.6;
// A garment with more than kTorsoShare of its vertices this far above its crotch covers the
// torso, not just the seat.
constexpr double kSeat_m = 0.3, kTorsoShare = 0.3;
// The torso may shrink this far to keep the shoulders of such a garment where the fill fit put
// them; a shorter one would not fit it (its hips went too high): the fill fit is kept.
constexpr double kMinTorso = 0.6;
// The fill fit's legs are kept unless the crotches say they are more than this far off.
constexpr double kTrustFill = 0.1;

// Where a line across the legs meets the leg on one side of its origin (`sign` > 0: ahead):
// its inner wall (the nearest hit) and its centre (halfway to the farthest hit; the inner wall
// where the line meets just one, as below the outer hem of shorts cut high at the side).
struct LegCrossing {
  bool met = false;
  bool through = false;           // met twice: the centre is the leg's
  double inner = 0, centre = 0;   // distances from the origin
};

LegCrossing leg_crossing(const std::vector<RayHit>& hits, double sign) {
  LegCrossing out;
  double nearest = INFINITY, farthest = -INFINITY;
  for (const RayHit& h : hits) {
    const double t = sign * h.t;
    if (t <= 0) continue;
    nearest = std::min(nearest, t), farthest = std::max(farthest, t), out.met = true;
  }
  out.through = farthest > nearest;
  out.inner = nearest;
  out.centre = 0.5 * (nearest + farthest);
  return out;
}

}  // namespace

Crotch find_crotch(const TriangleBvh& surface, double mid_x, double top, double bottom) {
  Crotch out;
  std::vector<RayHit> hits;
  bool met = false;
  double last_y = top, z_centre = 0;
  for (double y = top; y >= bottom; y -= kStep_m) {
    surface.line_hits(Vec3(mid_x, y, 0), Vec3::UnitZ(), hits);
    // One hit is still the garment: the back of a shirt open at the front, or of a V neck.
    if (!hits.empty()) {
      double lo = INFINITY, hi = -INFINITY;
      for (const RayHit& h : hits) lo = std::min(lo, h.t), hi = std::max(hi, h.t);
      met = true, last_y = y, z_centre = 0.5 * (lo + hi);
      continue;
    }
    if (!met) continue;  // above the top
    // The midline leaves the surface here: a crotch when a leg lies on either side below
    // (a body's thighs may touch there: the midline need not stay clear).
    const Vec3 below(mid_x, last_y - kBelow_m, z_centre);
    surface.line_hits(below, Vec3::UnitX(), hits);
    const LegCrossing left = leg_crossing(hits, 1), right = leg_crossing(hits, -1);
    // Legs close on either side; not the sleeves of a top reaching below its hem.
    if (!left.met || !right.met || left.inner > kMaxInseam_m || right.inner > kMaxInseam_m)
      return out;
    out.found = true;
    out.y = last_y;
    out.half_gap = 0.5 * (left.centre + right.centre);
    out.centred = left.through && right.through;
    return out;
  }
  return out;
}

BodyProportions trouser_legs(const TriMesh& garment, const TriangleBvh& garment_bvh,
                             const InsideTest& body_inside, double mid_x,
                             const JointHeights& joints, const BodyProportions& fitted) {
  const double hips_y = joints.hips, ankles_y = joints.ankles;
  if (garment.V.rows() == 0 || garment_bvh.empty() || body_inside.bvh().empty()) return fitted;
  const double garment_mid = 0.5 * (garment.V.col(0).minCoeff() + garment.V.col(0).maxCoeff());
  const Crotch cloth = find_crotch(garment_bvh, garment_mid, garment.V.col(1).maxCoeff(),
                                   garment.V.col(1).minCoeff());
  if (!cloth.found) return fitted;
  // A garment that also covers the torso well above its seat (overalls, a jumpsuit) showed
  // the fill fit its shoulders: they stay where it put them, the torso scaled to reach them.
  const bool covers_torso =
      (garment.V.col(1).array() > cloth.y + kSeat_m).cast<double>().mean() > kTorsoShare;
  const double feet = fitted.feet.y();
  const Crotch body = find_crotch(body_inside.bvh(), mid_x, hips_y, feet);
  if (!body.found || body.y - feet < kMinLegs_m || !(body.half_gap > 0)) return fitted;
  const double legs = std::clamp((cloth.y - feet) / (body.y - feet), kMinLegs, kMaxLegs);
  if (std::abs(legs / fitted.legs - 1) <= kTrustFill) return fitted;
  BodyProportions out = fitted;
  out.legs = legs;
  // The fill fit's width came with its height, which the crotches have just overruled: legs
  // not crossed through (shorts cut high at the side) keep this body's own spacing instead.
  out.width = cloth.centred && body.centred
                  ? std::clamp(cloth.half_gap / body.half_gap, kMinWidth, kMaxWidth)
                  : 1.0;
  // Hems below the ankles so scaled would cover the feet (this body's ankles sit higher up its
  // legs than the garment's body's did): the crotch to the ankles spans the crotch to the hems.
  const double hems = garment.V.col(1).minCoeff();
  if (hems < out.apply(Vec3(0, ankles_y, 0)).y() && ankles_y < body.y - kMinLegs_m) {
    out.legs = std::clamp((cloth.y - hems) / (body.y - ankles_y), kMinLegs, kMaxLegs);
    // The legs then scale about the height that keeps the crotches together.
    if (std::abs(out.legs - 1) > 1e-3)
      out.feet.y() = (cloth.y - out.legs * body.y) / (1 - out.legs);
  }
  if (!covers_torso) return out;
  const double shoulders = fitted.apply(Vec3(0, joints.shoulders, 0)).y();
  const double hips = out.apply(Vec3(0, hips_y, 0)).y();
  if (!(joints.shoulders - hips_y > kMinLegs_m)) return fitted;
  out.torso = (shoulders - hips) / (joints.shoulders - hips_y);
  return out.torso >= kMinTorso ? out : fitted;
}

}  // namespace gf
