#include "garment_proportions.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gf {

namespace {

constexpr int kSamples = 150;           // garment vertices probed (an even stride)
constexpr double kMinScale = 0.75, kMaxScale = 1.3;
constexpr double kMinGirth = 0.7, kMaxGirth = 1.4, kGirthStep = 0.05;
constexpr double kReach_m = 0.05;       // distances are clamped here (loose parts, far misses)
constexpr double kInsideCost = 3.0;     // cloth inside the body is worse than cloth off it
// Two scales must fit clearly better than one: a garment that shows only the torso (a short
// top) cannot tell the legs' length, and its one scale is as good as any split of it.
constexpr double kClearGain = 0.95;
// Only a garment mostly above the hips (a top, a jacket, a dress) is fitted with two scales:
// trousers show the legs but hardly the torso, and their hips sit best by the one scale.
constexpr double kTopShare = 0.6;

class ProportionCost {
 public:
  ProportionCost(const TriMesh& garment, const InsideTest& body, const BodyProportions& base,
                 const GarmentPose& pose)
      : body_(body), base_(base), pose_(pose) {
    const int stride = std::max(1, int(garment.V.rows()) / kSamples);
    for (int i = 0; i < int(garment.V.rows()); i += stride) samples_.push_back(garment.V.row(i));
  }

  // Mean clamped distance of the garment to the body scaled by p (and `girth` across), inside
  // counted kInsideCost times. The scaled body's distance at g is about the smaller scale
  // times the body's at the unscaled point.
  double operator()(double legs, double torso, double girth) const {
    BodyProportions p = base_;
    p.legs = legs;
    p.torso = torso;
    return cost(p, girth);
  }

  double cost(const BodyProportions& p, double girth) const {
    const double hips = p.apply(Vec3(p.feet.x(), p.hips_y, p.feet.z())).y();
    double sum = 0;
    for (const Vec3& g : rest_points(p)) {
      Vec3 q = p.invert(g);
      q.x() = p.feet.x() + (g.x() - p.feet.x()) / girth;
      q.z() = p.feet.z() + (g.z() - p.feet.z()) / girth;
      const double metric = std::min(girth, g.y() < hips ? p.legs : p.torso);
      const double d = metric * body_.signed_distance(q, nullptr, kReach_m / metric);
      sum += d < 0 ? kInsideCost * std::min(-d, kReach_m) : std::min(d, kReach_m);
    }
    return samples_.empty() ? 0.0 : sum / double(samples_.size());
  }

  // The best girth for these scales, by descent from `girth` in steps of kGirthStep, then half a
  // step either way; returns its cost.
  double best_girth(double legs, double torso, double& girth) const {
    BodyProportions p = base_;
    p.legs = legs;
    p.torso = torso;
    return best_girth(p, girth);
  }

  double best_girth(const BodyProportions& p, double& girth) const {
    double best = cost(p, girth);
    for (const double dir : {1.0, -1.0})
      for (double w = girth + dir * kGirthStep; w >= kMinGirth - 1e-9 && w <= kMaxGirth + 1e-9;
           w += dir * kGirthStep) {
        const double c = cost(p, w);
        if (!(c < best)) break;
        best = c, girth = w;
      }
    for (const double w : {girth - kGirthStep / 2, girth + kGirthStep / 2}) {
      const double c = cost(p, w);
      if (c < best) best = c, girth = w;
    }
    return best;
  }

  // The best girth (from a coarse scan) for p; returns its cost.
  double scan_girth(const BodyProportions& p, double& girth) const {
    double scan = std::numeric_limits<double>::infinity();
    girth = 1.0;
    for (double w = kMinGirth; w <= kMaxGirth + 1e-9; w += 2 * kGirthStep) {
      const double c = cost(p, w);
      if (c < scan) scan = c, girth = w;
    }
    return best_girth(p, girth);
  }

 private:
  // The samples where the body scaled by p, posed as the garment is, has them at rest (the
  // samples themselves for a garment on a body standing at rest); kept for the last p.
  const std::vector<Vec3>& rest_points(const BodyProportions& p) const {
    if (!pose_.pose || !pose_.rest) return samples_;
    const Vec3 key(p.legs, p.torso, p.width);
    if (mapped_.size() == samples_.size() && key == mapped_for_) return mapped_;
    const SkeletonPose posed = pose_.pose->on(scale_skeleton(*pose_.rest, p));
    mapped_.resize(samples_.size());
    for (size_t i = 0; i < samples_.size(); ++i) mapped_[i] = posed.to_rest(samples_[i]);
    mapped_for_ = key;
    return mapped_;
  }

  const InsideTest& body_;
  BodyProportions base_;
  GarmentPose pose_;
  std::vector<Vec3> samples_;
  mutable std::vector<Vec3> mapped_;
  mutable Vec3 mapped_for_ = Vec3::Zero();
};

}  // namespace

Vec3 BodyProportions::apply(const Vec3& p) const {
  const double hips = feet.y() + legs * (hips_y - feet.y());
  const double y = p.y() < hips_y ? feet.y() + legs * (p.y() - feet.y()) : hips + torso * (p.y() - hips_y);
  return Vec3(feet.x() + width * (p.x() - feet.x()), y, feet.z() + width * (p.z() - feet.z()));
}

Vec3 BodyProportions::invert(const Vec3& p) const {
  const double hips = feet.y() + legs * (hips_y - feet.y());
  const double y = p.y() < hips ? feet.y() + (p.y() - feet.y()) / legs : hips_y + (p.y() - hips) / torso;
  return Vec3(feet.x() + (p.x() - feet.x()) / width, y, feet.z() + (p.z() - feet.z()) / width);
}

double posed_fill_cost(const TriMesh& garment, const InsideTest& body_inside, const Vec3& feet,
                       double hips_y, const GarmentPose& pose, double& girth) {
  BodyProportions base;
  base.feet = feet;
  base.hips_y = hips_y;
  const ProportionCost cost(garment, body_inside, base, pose);
  return girth > 0 ? cost.best_girth(base, girth) : cost.scan_girth(base, girth);
}

double fit_body_height(const TriMesh& garment, const InsideTest& body_inside, const Vec3& feet,
                       double hips_y, const GarmentPose& pose) {
  constexpr double kHeightStep = 0.05;
  // Another height must fit clearly better, and differ by more than the spread measured on
  // garments against the body they were made on (up to 2.5 %).
  constexpr double kHeightGain = 0.9, kMinChange = 0.04;
  if (garment.V.rows() == 0) return 1.0;
  BodyProportions base;
  base.feet = feet;
  base.hips_y = hips_y;
  const ProportionCost cost(garment, body_inside, base, pose);
  auto at = [&](double h) {
    BodyProportions p = base;
    p.legs = p.torso = p.width = h;
    return p;
  };
  double own_girth = 1.0;
  const double own = cost.scan_girth(at(1.0), own_girth);
  // Heights from the body's own outwards (each starts from its neighbour's girth), then
  // halving steps around the best.
  double best = own, best_height = 1.0, best_girth = own_girth;
  for (const double dir : {1.0, -1.0}) {
    double girth = own_girth;
    for (double h = 1.0 + dir * kHeightStep; h >= kMinScale - 1e-9 && h <= kMaxScale + 1e-9;
         h += dir * kHeightStep) {
      const double c = cost.best_girth(at(h), girth);
      if (c < best) best = c, best_height = h, best_girth = girth;
    }
  }
  for (double step = kHeightStep / 2; step > 0.005; step /= 2) {
    const double centre = best_height;
    for (const double h : {centre - step, centre + step}) {
      double girth = best_girth;
      const double c = cost.best_girth(at(h), girth);
      if (c < best) best = c, best_height = h, best_girth = girth;
    }
  }
  return best < kHeightGain * own && std::abs(best_height - 1) > kMinChange ? best_height : 1.0;
}

BodyProportions fit_body_proportions(const TriMesh& garment, const InsideTest& body_inside,
                                     const Vec3& feet, double hips_y, double start_scale,
                                     const GarmentPose& pose) {
  BodyProportions out;
  out.feet = feet;
  out.hips_y = hips_y;
  out.legs = out.torso = out.width = start_scale;
  if (garment.V.rows() == 0 || !(hips_y > feet.y())) return out;
  const double hips = out.apply(Vec3(feet.x(), hips_y, feet.z())).y();
  if ((garment.V.col(1).array() > hips).cast<double>().mean() < kTopShare) return out;
  const ProportionCost cost(garment, body_inside, out, pose);
  // The girth of the one-scale body from a coarse scan, then descent.
  double girth = 1.0;
  const double one_scale = cost.scan_girth(out, girth);
  // Coordinate descent on the two scales, in halving steps; each keeps going while it gains.
  // A move is tried at the current girth (it changes slowly), which is refitted once taken.
  double best = one_scale, legs = start_scale, torso = start_scale;
  for (const double step : {0.04, 0.02, 0.01}) {
    for (bool moved = true; moved;) {
      moved = false;
      for (int which = 0; which < 2; ++which)
        for (const double dir : {1.0, -1.0}) {
          double l = legs, t = torso;
          (which == 0 ? l : t) += dir * step;
          if (l < kMinScale || l > kMaxScale || t < kMinScale || t > kMaxScale) continue;
          if (!(cost(l, t, girth) < best)) continue;
          legs = l, torso = t, moved = true;
          best = cost.best_girth(l, t, girth);
        }
    }
  }
  if (best < kClearGain * one_scale) out.legs = legs, out.torso = torso;
  return out;
}

Skeleton scale_skeleton(const Skeleton& s, const BodyProportions& proportions) {
  Skeleton out = s;
  for (int b = 0; b < s.size(); ++b) {
    out.head.row(b) = proportions.apply(s.head.row(b).transpose()).transpose();
    out.tail.row(b) = proportions.apply(s.tail.row(b).transpose()).transpose();
  }
  return out;
}

}  // namespace gf
