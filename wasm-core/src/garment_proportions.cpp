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
  ProportionCost(const TriMesh& garment, const InsideTest& body, const BodyProportions& base)
      : garment_(garment), body_(body), base_(base) {
    stride_ = std::max(1, int(garment.V.rows()) / kSamples);
  }

  // Mean clamped distance of the garment to the body scaled by p (and `girth` across), inside
  // counted kInsideCost times. The scaled body's distance at g is about the smaller scale
  // times the body's at the unscaled point.
  double operator()(double legs, double torso, double girth) const {
    BodyProportions p = base_;
    p.legs = legs;
    p.torso = torso;
    const double hips = p.apply(Vec3(p.feet.x(), p.hips_y, p.feet.z())).y();
    double sum = 0;
    int count = 0;
    for (int i = 0; i < int(garment_.V.rows()); i += stride_) {
      const Vec3 g = garment_.V.row(i);
      Vec3 q = p.invert(g);
      q.x() = p.feet.x() + (g.x() - p.feet.x()) / girth;
      q.z() = p.feet.z() + (g.z() - p.feet.z()) / girth;
      const double metric = std::min(girth, g.y() < hips ? legs : torso);
      const double d = metric * body_.signed_distance(q, nullptr, kReach_m / metric);
      sum += d < 0 ? kInsideCost * std::min(-d, kReach_m) : std::min(d, kReach_m);
      ++count;
    }
    return count ? sum / count : 0.0;
  }

  // The best girth for these scales, by descent from `girth` in steps of kGirthStep, then half a
  // step either way; returns its cost.
  double best_girth(double legs, double torso, double& girth) const {
    double best = (*this)(legs, torso, girth);
    for (const double dir : {1.0, -1.0})
      for (double w = girth + dir * kGirthStep; w >= kMinGirth - 1e-9 && w <= kMaxGirth + 1e-9;
           w += dir * kGirthStep) {
        const double c = (*this)(legs, torso, w);
        if (!(c < best)) break;
        best = c, girth = w;
      }
    for (const double w : {girth - kGirthStep / 2, girth + kGirthStep / 2}) {
      const double c = (*this)(legs, torso, w);
      if (c < best) best = c, girth = w;
    }
    return best;
  }

 private:
  const TriMesh& garment_;
  const InsideTest& body_;
  BodyProportions base_;
  int stride_ = 1;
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

BodyProportions fit_body_proportions(const TriMesh& garment, const InsideTest& body_inside,
                                     const Vec3& feet, double hips_y, double start_scale) {
  BodyProportions out;
  out.feet = feet;
  out.hips_y = hips_y;
  out.legs = out.torso = out.width = start_scale;
  if (garment.V.rows() == 0 || !(hips_y > feet.y())) return out;
  const double hips = out.apply(Vec3(feet.x(), hips_y, feet.z())).y();
  if ((garment.V.col(1).array() > hips).cast<double>().mean() < kTopShare) return out;
  const ProportionCost cost(garment, body_inside, out);
  // The girth of the one-scale body from a coarse scan, then descent.
  double girth = 1.0, scan = std::numeric_limits<double>::infinity();
  for (double w = kMinGirth; w <= kMaxGirth + 1e-9; w += 2 * kGirthStep) {
    const double c = cost(start_scale, start_scale, w);
    if (c < scan) scan = c, girth = w;
  }
  const double one_scale = cost.best_girth(start_scale, start_scale, girth);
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
