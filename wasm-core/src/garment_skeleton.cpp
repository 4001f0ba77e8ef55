#include "garment_skeleton.h"

#include <array>
#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "garment_legs.h"
#include "garment_proportions.h"
#include "skeleton_pose.h"
#include "skeleton_tree.h"

namespace gf {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kDeg = kPi / 180;
constexpr double kSame_m = 1e-3;          // a tail this close to a head is at that joint
constexpr double kMinSegment_m = 0.06;    // shorter limb segments (hands, toes) just follow
constexpr double kBend = 20 * kDeg;       // a limb's segments end where the chain bends more
constexpr double kLongSegment_m = 0.15;   // or where they are this long
constexpr double kMaxShift_m = 0.05;      // how far a shoulder or hip may move to a tube's axis
constexpr double kPriorWeight = 0.1;      // cost of turning a segment 90 degrees from the guess
// Cloth further than this on either side of a limb is no sleeve or trouser leg around it (the
// torso around an arm turned into it, a skirt around a leg).
constexpr double kMaxTubeHalf_m = 0.15;
// A limb points away from the body's midline, or at most this far towards it (x of a unit
// direction): an arm turned into the torso finds the torso's cloth centred around it.
constexpr double kMaxInward = 0.15;
constexpr double kSampleAt[] = {0.2, 0.45, 0.7, 0.95};  // points along a segment, fractions
// A segment is in a tube when this fraction of its points are (a short sleeve covers two of
// the four points of the upper arm).
constexpr double kInTube = 0.5;
// A segment already in its tube (most of its points in it) keeps its place: a garment made on
// a body like this one (tights, a loose jacket) fits best on the body's own joints, which need
// not lie on a tube's geometric axis (an arm rests on the top of a loose sleeve).
constexpr double kAlreadyIn = 0.75;
// A garment whose thighs turn more than this from the body's rest pose was modelled seated:
// the body is measured against it posed so. (Smaller turns, of walking legs or raised arms,
// measured so fitted worse than standing on the reference garments.)
constexpr double kPosed = 45 * kDeg;

// Unit vectors u, w with (d, u, w) orthonormal.
void perpendiculars(const Vec3& d, Vec3& u, Vec3& w) {
  const Vec3 a = std::abs(d.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  u = d.cross(a).normalized();
  w = d.cross(u).normalized();
}

// The four lines across a bone of direction d (d unit): even directions in its normal plane.
std::array<Vec3, 4> lines_across(const Vec3& d) {
  Vec3 u, w;
  perpendiculars(d, u, w);
  return {u, w, (u + w).normalized(), (u - w).normalized()};
}

// The cloth along a line through p: the nearest hit on each side.
struct Across {
  bool enclosed = false;   // cloth on both sides
  double centre = 0;       // the midpoint between them, as an offset from p along the line
  double half = 0;         // half the distance between them
};

Across across(const TriangleBvh& bvh, const Vec3& p, const Vec3& dir, std::vector<RayHit>& hits) {
  bvh.line_hits(p, dir, hits);
  double before = -std::numeric_limits<double>::infinity();
  double after = std::numeric_limits<double>::infinity();
  for (const RayHit& h : hits) {
    if (h.t <= 0) before = std::max(before, h.t);
    if (h.t >= 0) after = std::min(after, h.t);
  }
  Across a;
  if (!std::isfinite(before) || !std::isfinite(after)) return a;
  a.enclosed = true;
  a.centre = 0.5 * (before + after);
  a.half = std::max(0.5 * (after - before), 1e-6);
  return a;
}

// An arm or a leg: bones from its root (shoulder or hip joint) to its end (finger or toe).
struct Limb {
  std::vector<int> chain;
  bool leg = false;
  double side = 1;   // +1: on the body's left (+X), -1: right
};

// The skeleton's parts, found from its shape alone (names differ between rigs): the feet are
// the lowest joints on each side, the hands the most lateral joints outside the legs, the
// head the highest joint. Empty limbs when the shape is not a standing human's.
struct Parts {
  std::vector<Limb> limbs;
  std::vector<char> torso;   // per bone: on the chain from the pelvis to the neck base
  double mid_x = 0;          // the pelvis' x (the body's plane of symmetry)
  bool found = false;
};

// The chain of bones after `from` (exclusive) down to `to`, root side first.
std::vector<int> path_below(const Skeleton& s, int from, int to) {
  std::vector<int> up = ancestors(s, to);
  const auto stop = std::find(up.begin(), up.end(), from);
  std::vector<int> out(up.begin(), stop);
  std::reverse(out.begin(), out.end());
  return out;
}

Parts find_parts(const Skeleton& s) {
  Parts parts;
  const int n = s.size();
  parts.torso.assign(size_t(n), 0);
  const FeetAndTop ends = feet_and_top(s);
  const int* foot = ends.foot;
  const int top = ends.top, pelvis = ends.pelvis;
  int hand[2] = {-1, -1};
  if (pelvis < 0) return parts;
  parts.mid_x = s.head(pelvis, 0);
  std::vector<char> in_leg(size_t(n), 0);
  std::vector<int> legs[2];
  for (int k = 0; k < 2; ++k) {
    legs[k] = path_below(s, pelvis, foot[k]);
    for (int b : legs[k]) in_leg[size_t(b)] = 1;
  }
  for (int b = 0; b < n; ++b)
    if (s.parent[size_t(b)] >= 0 && in_leg[size_t(s.parent[size_t(b)])]) in_leg[size_t(b)] = 1;
  for (int b = 0; b < n; ++b) {
    if (in_leg[size_t(b)]) continue;
    const int k = s.head(b, 0) >= parts.mid_x ? 0 : 1;
    if (hand[k] < 0 ||
        std::abs(s.head(b, 0) - parts.mid_x) > std::abs(s.head(hand[k], 0) - parts.mid_x))
      hand[k] = b;
  }
  if (hand[0] < 0 || hand[1] < 0 || hand[0] == top || hand[1] == top) return parts;
  int branch[2];
  for (int k = 0; k < 2; ++k) branch[k] = common_ancestor(s, hand[k], top);
  if (branch[0] < 0 || branch[1] < 0) return parts;
  const int chest = std::max(branch[0], branch[1]);  // parents come first: the higher one
  const std::vector<int> neck_path = path_below(s, chest, top);
  if (neck_path.empty()) return parts;
  const int neck = neck_path.front();
  for (int b : ancestors(s, neck)) {
    parts.torso[size_t(b)] = 1;
    if (b == pelvis) break;
  }
  const double torso_length = (s.head.row(neck) - s.head.row(pelvis)).norm();
  for (int k = 0; k < 2; ++k) {
    // Arm root: the first joint clearly out of the torso (a clavicle starts at the midline).
    Limb arm;
    arm.side = k == 0 ? 1 : -1;
    for (int b : path_below(s, branch[k], hand[k]))
      if (!arm.chain.empty() || std::abs(s.head(b, 0) - parts.mid_x) > 0.25 * torso_length)
        arm.chain.push_back(b);
    // Leg root: the first joint a good part of the way out to the foot.
    Limb leg;
    leg.leg = true;
    leg.side = k == 0 ? 1 : -1;
    const double foot_lateral = std::abs(s.head(foot[k], 0) - parts.mid_x);
    for (int b : legs[k])
      if (!leg.chain.empty() || std::abs(s.head(b, 0) - parts.mid_x) > 0.4 * foot_lateral)
        leg.chain.push_back(b);
    if (arm.chain.empty() || leg.chain.empty()) return Parts{};
    parts.limbs.push_back(arm);
    parts.limbs.push_back(leg);
  }
  parts.found = true;
  return parts;
}

// Joints along a limb: the heads of its bones, then the last bone's tail.
std::vector<Vec3> chain_points(const Skeleton& s, const Limb& limb) {
  std::vector<Vec3> p;
  for (int b : limb.chain) p.push_back(s.head.row(b).transpose());
  p.push_back(s.tail.row(limb.chain.back()).transpose());
  return p;
}

// Pieces of a limb, as [start, end] indices into its chain points: a piece ends where the chain
// turns by more than kBend, or at a joint kLongSegment_m or more along it (an elbow, a knee, a
// wrist, even when straight: a short sleeve covers an upper arm, not the whole arm).
std::vector<std::pair<int, int>> limb_segments(const std::vector<Vec3>& p) {
  std::vector<std::pair<int, int>> out;
  int start = 0;
  const int m = int(p.size()) - 1;
  for (int i = 1; i < m; ++i) {
    const Vec3 so_far = p[size_t(i)] - p[size_t(start)], next = p[size_t(i) + 1] - p[size_t(i)];
    if (so_far.norm() < 0.04 || next.norm() < 0.015) continue;
    const bool bend = std::acos(std::clamp(so_far.normalized().dot(next.normalized()), -1.0, 1.0)) > kBend;
    if (bend || (so_far.norm() >= kLongSegment_m && next.norm() >= kMinSegment_m)) {
      out.emplace_back(start, i);
      start = i;
    }
  }
  out.emplace_back(start, m);
  return out;
}

// Smallest rotation taking unit a to unit b.
Eigen::Matrix3d turn(const Vec3& a, const Vec3& b) {
  return Quat::FromTwoVectors(a, b).toRotationMatrix();
}

// Moves bone `root` and every bone below it by x -> R (x - pivot) + pivot + shift, and the tail
// of any other bone that ends at root's head (so that bones stay joined).
void move_subtree(Skeleton& s, int root, const Eigen::Matrix3d& R, const Vec3& pivot,
                  const Vec3& shift) {
  const int n = s.size();
  std::vector<char> in(size_t(n), 0);
  in[size_t(root)] = 1;
  for (int b = root + 1; b < n; ++b)
    if (s.parent[size_t(b)] >= 0 && in[size_t(s.parent[size_t(b)])]) in[size_t(b)] = 1;
  const Vec3 old_head = s.head.row(root);
  auto map = [&](const Vec3& x) { return Vec3(R * (x - pivot) + pivot + shift); };
  for (int b = 0; b < n; ++b) {
    if (in[size_t(b)]) {
      s.head.row(b) = map(s.head.row(b).transpose()).transpose();
      s.tail.row(b) = map(s.tail.row(b).transpose()).transpose();
    } else if ((s.tail.row(b).transpose() - old_head).norm() < kSame_m) {
      s.tail.row(b) = map(old_head).transpose();
    }
  }
}

// How well a limb segment from p along d (unit), of length len, lies in a tube of cloth.
struct SegmentFit {
  double cost = 1;         // mean over its points: (offset / half width)^2 in a tube, else 1
  double enclosed = 0;     // fraction of its points in a tube of cloth
  Vec3 offset = Vec3::Zero();  // mean offset from the points to the tube's axis
};

// How far the limb fitter looks. The pose of a garment is first searched for on the body's
// skeleton at its own height, whose hips or shoulders may sit well off the tubes' axes (a
// seated garment made on a taller body): looser, it accepts points further off a tube's axis,
// turns thighs past 90 degrees (to sit) and moves a root further onto the axis.
struct LimbReach {
  double off_axis = 0.5;        // of the tube's half width, for a point to be in the tube
  double max_turn = 90 * kDeg;  // from the segment's direction
  double max_shift_m = kMaxShift_m;
};
const LimbReach kLoose{0.85, 110 * kDeg, 0.1};

class LimbFitter {
 public:
  LimbFitter(const TriangleBvh& bvh, double mid_x, const LimbReach& reach = {})
      : bvh_(bvh), mid_x_(mid_x), reach_(reach) {}
  double max_shift() const { return reach_.max_shift_m; }

  SegmentFit measure(const Vec3& p, const Vec3& d, double len, bool leg) const {
    SegmentFit fit;
    const std::array<Vec3, 4> lines = lines_across(d);
    double cost = 0;
    int count = 0, in_tube = 0, centred = 0;
    for (size_t i = 0; i < std::size(kSampleAt); ++i) {
      const Vec3 x = p + kSampleAt[i] * len * d;
      // A leg in a tube it shares with the other leg (a skirt) says nothing about its axis.
      if (leg) {
        const Across lateral = across(bvh_, x, Vec3::UnitX(), hits_);
        const double mirror = 2 * mid_x_ - x.x() - x.x();  // from x to the mirrored point
        if (lateral.enclosed && std::abs(mirror - lateral.centre) < lateral.half) continue;
      }
      // In a tube: cloth all around, near on every side, the point not far off its middle (an
      // arm turned into the side of a bodice has cloth around it, but far to one side).
      double sample_cost = 0;
      bool tube = true;
      Vec3 offset = Vec3::Zero();
      for (const Vec3& l : lines) {
        const Across a = across(bvh_, x, l, hits_);
        const double r = a.enclosed ? a.centre / a.half : 1.0;
        tube = tube && a.enclosed && a.half <= kMaxTubeHalf_m && std::abs(r) <= reach_.off_axis;
        sample_cost += std::min(1.0, r * r) / lines.size();
        offset += (2.0 / lines.size()) * a.centre * l;
      }
      ++count;
      if (!tube) {
        cost += 1;
        continue;
      }
      ++in_tube;
      cost += sample_cost;
      // The first point is near the shoulder or hip, in the torso's cloth: it scores the
      // direction but does not say where the tube's axis is.
      if (i > 0) {
        fit.offset += offset;
        ++centred;
      }
    }
    if (count == 0) return fit;
    fit.cost = cost / count;
    fit.enclosed = double(in_tube) / count;
    if (centred > 0) fit.offset /= centred;
    return fit;
  }

  // The direction near d0 (within 90 degrees) whose segment lies best in a tube; d0 when no
  // direction puts kInTube of its points in one.
  Vec3 best_direction(const Vec3& p, const Vec3& d0, double len, const Limb& limb) const {
    const bool leg = limb.leg;
    Vec3 best = d0;
    double best_score = std::numeric_limits<double>::infinity();
    double best_enclosed = 0;
    auto consider = [&](const Vec3& d) {
      if (d.x() * limb.side < -kMaxInward) return;
      const double angle = std::acos(std::clamp(d.dot(d0), -1.0, 1.0)) / (kPi / 2);
      const SegmentFit f = measure(p, d, len, leg);
      const double score = f.cost + kPriorWeight * angle * angle;
      if (score < best_score) best_score = score, best = d, best_enclosed = f.enclosed;
    };
    // Coarse: cones of 10..90 degrees around d0, then finer cones around the best.
    consider(d0);
    sweep(d0, 10 * kDeg, reach_.max_turn, 10 * kDeg, 12, consider);
    for (const double step : {5 * kDeg, 2.5 * kDeg, 1.25 * kDeg}) {
      const Vec3 centre = best;
      sweep(centre, step, step, step, 8, consider);
    }
    return best_enclosed >= kInTube ? best : d0;
  }

 private:
  template <typename F>
  static void sweep(const Vec3& axis, double from, double to, double step, int around, F&& f) {
    Vec3 u, w;
    perpendiculars(axis, u, w);
    for (double theta = from; theta <= to + 1e-9; theta += step)
      for (int k = 0; k < around; ++k) {
        const double phi = 2 * kPi * k / around;
        f(Vec3(std::cos(theta) * axis +
               std::sin(theta) * (std::cos(phi) * u + std::sin(phi) * w)));
      }
  }

  const TriangleBvh& bvh_;
  double mid_x_;
  LimbReach reach_;
  mutable std::vector<RayHit> hits_;
};

// The chain point where the hand or foot starts: the first bone with 3 or more children
// (fingers, toes), else the last bone (a rig without fingers). Its segments are not fitted: a
// cuff around a wrist says nothing about which way the hand points.
int hand_or_foot(const Skeleton& s, const Limb& limb) {
  for (size_t i = 1; i < limb.chain.size(); ++i) {
    const int b = limb.chain[i];
    if (std::count(s.parent.begin(), s.parent.end(), b) >= 3) return int(i);
  }
  return int(limb.chain.size()) - 1;
}

// Turns each segment of a limb, from its root, into the tube around it (see the header); the
// root segment may also move sideways (up to kMaxShift_m) onto the tube's axis. A segment
// already in its tube is left as it is. Stops at the
// hand or foot, or at the first segment that lies in no tube: the rest of the limb has turned
// with its parents.
void fit_limb(Skeleton& s, const Limb& limb, const LimbFitter& fitter) {
  const std::vector<std::pair<int, int>> segments = limb_segments(chain_points(s, limb));
  const int end = hand_or_foot(s, limb);
  for (size_t k = 0; k < segments.size(); ++k) {
    const auto [a, e] = segments[k];
    if (a >= end) break;
    const std::vector<Vec3> p = chain_points(s, limb);
    const Vec3 from = p[size_t(a)], span = p[size_t(e)] - from;
    const double len = span.norm();
    if (len < kMinSegment_m) break;
    const Vec3 d0 = span / len;
    const SegmentFit here = fitter.measure(from, d0, len, limb.leg);
    if (here.enclosed >= kAlreadyIn) continue;
    const Vec3 d = fitter.best_direction(from, d0, len, limb);
    if (d == d0 && here.enclosed < kInTube) break;
    const int bone = limb.chain[size_t(a)];
    move_subtree(s, bone, turn(d0, d), from, Vec3::Zero());
    if (k == 0) {
      Vec3 shift = fitter.measure(from, d, len, limb.leg).offset;
      shift -= shift.dot(d) * d;
      if (shift.norm() > fitter.max_shift()) shift *= fitter.max_shift() / shift.norm();
      move_subtree(s, bone, Eigen::Matrix3d::Identity(), from, shift);
    }
  }
}

// Whether the cloth surrounds bone b somewhere along it below height max_y (head, and a quarter,
// half and three quarters of the way to its end): a minimal rig's long spine bone starts at the
// waist, below a short top, so its head alone would say nothing.
bool bone_surrounded(const TriangleBvh& bvh, const Skeleton& s, int b, double max_y,
                     std::vector<RayHit>& hits) {
  Vec3 end = s.tail.row(b).transpose();
  if ((end - s.head.row(b).transpose()).norm() < 0.01)
    for (int c = 0; c < s.size(); ++c)
      if (s.parent[size_t(c)] == b) {
        end = s.head.row(c).transpose();
        break;
      }
  const Vec3 head = s.head.row(b).transpose();
  const Vec3 d = (end - head).norm() >= 0.01 ? Vec3((end - head).normalized()) : Vec3::UnitY();
  for (const double t : {0.0, 0.25, 0.5, 0.75}) {
    const Vec3 p = head + t * (end - head);
    if (p.y() > max_y) continue;
    int enclosed = 0;
    for (const Vec3& l : lines_across(d)) enclosed += across(bvh, p, l, hits).enclosed;
    if (enclosed >= 2) return true;
  }
  return false;
}

// Error naming what the garment lacks when it surrounds no bone of the torso or legs.
void require_torso_or_legs(const TriMesh& garment, const TriangleBvh& bvh, const Skeleton& s,
                           const Parts& parts, const std::vector<double>& c) {
  const int n = s.size();
  std::vector<char> in_arm(size_t(n), 0), in_leg(size_t(n), 0);
  for (const Limb& limb : parts.limbs)
    for (int b : limb.chain) (limb.leg ? in_leg : in_arm)[size_t(b)] = 1;
  // The torso counts below the shoulders (the arms' roots): a hat or a scarf surrounds the neck.
  double shoulders = std::numeric_limits<double>::infinity();
  for (const Limb& limb : parts.limbs)
    if (!limb.leg && !limb.chain.empty()) shoulders = std::min(shoulders, s.head(limb.chain.front(), 1));
  std::vector<RayHit> hits;
  int body = 0, arms = 0, other = 0;
  for (int b = 0; b < n; ++b) {
    const bool torso_or_leg = !parts.found || parts.torso[size_t(b)] || in_leg[size_t(b)];
    if (torso_or_leg && bone_surrounded(bvh, s, b, in_leg[size_t(b)] ? std::numeric_limits<double>::infinity() : shoulders, hits)) ++body;
    else if (c[size_t(b)] >= 0.5) ++(in_arm[size_t(b)] ? arms : other);
  }
  if (body >= 1) return;
  // A garment mostly below the shoulders is clothing on the body even when the skeleton placed
  // in it surrounds no bone (a body far from the garment's own): it is fitted as placed. One
  // mostly above them (a hat, a scarf) is not.
  double top = shoulders;
  if (!std::isfinite(top)) {
    top = -std::numeric_limits<double>::infinity();
    for (int b = 0; b < n; ++b) top = std::max({top, s.head(b, 1), s.tail(b, 1)});
  }
  const double below = (garment.V.col(1).array() < top).cast<double>().mean();
  if (below >= 0.5) return;
  throw Error(Status::no_overlap,
              "no skeleton can be found in this garment: it surrounds no bone of the torso or legs "
              "(it surrounds " + std::to_string(arms) + " arm joints and " + std::to_string(other) +
                  " others, e.g. of the head): a hat, a scarf or an accessory has no torso to place "
                  "a skeleton in; give its skeleton by hand");
}

// Where a skeleton stands: its feet (mean x and z of its joints, y of the lowest) and the
// heights of its hips, ankles and shoulders; found false for a malformed skeleton or one whose
// arms and legs are not found.
struct Stance {
  Vec3 feet = Vec3::Zero();
  JointHeights joints;   // garment_legs.h
  bool found = false;
};

Stance stance_of(const Skeleton& s) {
  Stance out;
  // A malformed skeleton is left to auto_garment_skeleton, which says what is wrong with it.
  if (s.size() == 0 || s.head.rows() != s.size() || s.tail.rows() != s.size() ||
      !s.head.allFinite() || !s.tail.allFinite())
    return out;
  for (int b = 0; b < s.size(); ++b)
    if (s.parent[size_t(b)] >= b || s.parent[size_t(b)] < -1) return out;
  double floor_y = std::numeric_limits<double>::infinity();
  for (int b = 0; b < s.size(); ++b) {
    out.feet += 0.5 * (s.head.row(b) + s.tail.row(b)).transpose();
    floor_y = std::min({floor_y, s.head(b, 1), s.tail(b, 1)});
  }
  out.feet /= double(s.size());
  out.feet.y() = floor_y;
  const Parts parts = find_parts(s);
  if (!parts.found) return out;
  for (const Limb& limb : parts.limbs)   // two arms and two legs: the means of the sides
    if (!limb.leg) out.joints.shoulders += 0.5 * s.head(limb.chain.front(), 1);
    else out.joints.hips += 0.5 * s.head(limb.chain.front(), 1),
         out.joints.ankles += 0.5 * s.head(limb.chain[size_t(hand_or_foot(s, limb))], 1);
  out.found = true;
  return out;
}

// The body skeleton scaled to the proportions of the body the garment was made on
// (garment_proportions.h; trousers: garment_legs.h): its height (fitted with the body posed as
// `pose`, or standing), and its legs against its torso; `scaled` says whether it was. Unchanged
// without the body's inside test or when its arms and legs are not found (a spine alone).
Skeleton made_for(const TriMesh& garment, const TriangleBvh& garment_bvh, const Skeleton& s,
                  const InsideTest* body_inside, const SkeletonPose* pose, bool& scaled) {
  scaled = false;
  if (!body_inside || garment.V.rows() == 0) return s;
  const Stance stance = stance_of(s);
  if (!stance.found) return s;
  const Parts parts = find_parts(s);
  GarmentPose posed;
  if (pose) posed.rest = &s, posed.pose = pose;
  const double height = pose ? fit_body_height(garment, *body_inside, stance.feet, stance.joints.hips, posed)
                             : garment_body_height(garment, *body_inside, stance.feet);
  // Trousers tell their legs' length by their crotch, whatever the fill fit found.
  const BodyProportions proportions = trouser_legs(
      garment, garment_bvh, *body_inside, parts.mid_x, stance.joints,
      fit_body_proportions(garment, *body_inside, stance.feet, stance.joints.hips, height, posed));
  Skeleton out = scale_skeleton(s, proportions);
  scaled = true;
  // The arms keep the one height scale's shape (a torso longer than this body's need not come
  // with longer arms): their heights below the shoulders, where the torso put them, are
  // scaled back from the torso's scale to the one scale (widths already are the one scale's).
  const double arm_scale = height / proportions.torso;
  for (const Limb& limb : parts.limbs) {
    if (limb.leg || std::abs(arm_scale - 1) < 1e-9) continue;
    const int root = limb.chain.front();
    const Vec3 pivot = out.head.row(root).transpose();
    std::vector<char> in(size_t(s.size()), 0);
    in[size_t(root)] = 1;
    for (int b = root + 1; b < s.size(); ++b)
      if (s.parent[size_t(b)] >= 0 && in[size_t(s.parent[size_t(b)])]) in[size_t(b)] = 1;
    for (int b = root; b < s.size(); ++b) {
      if (!in[size_t(b)]) continue;
      out.head(b, 1) = pivot.y() + arm_scale * (out.head(b, 1) - pivot.y());
      out.tail(b, 1) = pivot.y() + arm_scale * (out.tail(b, 1) - pivot.y());
    }
  }
  return out;
}

// The skeleton with only its legs turned into the garment's leg tubes, loosely (kLoose): enough
// to tell a seated garment, at a fraction of a full placement's cost.
Skeleton legs_fitted(const TriangleBvh& garment_bvh, const Skeleton& rest) {
  Skeleton s = rest;
  const Parts parts = find_parts(s);
  const LimbFitter fitter(garment_bvh, parts.mid_x, kLoose);
  for (const Limb& limb : parts.limbs)
    if (limb.leg) fit_limb(s, limb, fitter);
  return s;
}

// Whether both thighs of `posed` point forwards (+Z, within 45 degrees), more than `radians`
// away from where they point in `rest`: a seated garment. (One thigh turned alone is more
// often a leg turned wrongly, in a skirt or on a body far from the garment's.)
bool thighs_turned(const Skeleton& rest, const Skeleton& posed, double radians) {
  const Parts parts = find_parts(rest);
  int turned = 0;
  for (const Limb& limb : parts.limbs) {
    if (!limb.leg) continue;
    const std::vector<Vec3> r = chain_points(rest, limb), p = chain_points(posed, limb);
    const auto [a, e] = limb_segments(r).front();
    const Vec3 dr = r[size_t(e)] - r[size_t(a)], dp = p[size_t(e)] - p[size_t(a)];
    if (dr.norm() < 1e-6 || dp.norm() < 1e-6) return false;
    const double angle = std::acos(std::clamp(dr.normalized().dot(dp.normalized()), -1.0, 1.0));
    if (angle <= radians || dp.normalized().z() < std::cos(45 * kDeg)) return false;
    ++turned;
  }
  return turned == 2;
}

// The posed skeleton leaned forwards (about the body's left-right axis) at the lumbar joint,
// the first torso joint clearly above the hips (a seated body leans forwards): the lean in
// [0, 24] degrees at which the body so posed fills the garment best, kept only when it fills
// it clearly better than upright. (Leaning back was found only wrongly, on bodies of another
// shape than the garment's.)
Skeleton fit_lean(const TriMesh& garment, const InsideTest& body_inside, const Skeleton& rest,
                  const Skeleton& posed) {
  constexpr double kMaxLean = 24 * kDeg, kClearGain = 0.9;
  const Stance stance = stance_of(rest);
  if (!stance.found) return posed;
  const Parts parts = find_parts(posed);
  int lumbar = -1;
  for (int b = 0; b < posed.size() && lumbar < 0; ++b)
    if (parts.torso[size_t(b)] && posed.head(b, 1) > stance.joints.hips + 0.05) lumbar = b;
  if (lumbar < 0) return posed;
  auto leaned = [&](double angle) {
    Skeleton s = posed;
    move_subtree(s, lumbar, Eigen::AngleAxisd(angle, Vec3::UnitX()).toRotationMatrix(),
                 posed.head.row(lumbar).transpose(), Vec3::Zero());
    return s;
  };
  double upright_girth = 0;  // scanned; each lean's is searched from it (it changes slowly)
  const SkeletonPose upright_pose(rest, posed, true);
  const double upright = posed_fill_cost(garment, body_inside, stance.feet, stance.joints.hips,
                                         GarmentPose{&rest, &upright_pose}, upright_girth);
  auto cost = [&](double angle) {
    const SkeletonPose pose(rest, leaned(angle), true);
    double girth = upright_girth;
    return posed_fill_cost(garment, body_inside, stance.feet, stance.joints.hips, GarmentPose{&rest, &pose}, girth);
  };
  double best = upright, best_angle = 0;
  for (double a = 6 * kDeg; a <= kMaxLean + 1e-9; a += 6 * kDeg) {
    const double c = cost(a);
    if (c < best) best = c, best_angle = a;
  }
  for (const double step : {3 * kDeg, 1.5 * kDeg}) {
    const double centre = best_angle;
    for (const double a : {centre - step, centre + step}) {
      if (a <= 0) continue;
      const double c = cost(a);
      if (c < best) best = c, best_angle = a;
    }
  }
  return best < kClearGain * upright ? leaned(best_angle) : posed;
}

}  // namespace

std::vector<double> joint_confidence(const TriangleBvh& bvh, const Skeleton& s) {
  const int n = s.size();
  std::vector<double> out(size_t(n), 0.0);
  std::vector<RayHit> hits;
  for (int b = 0; b < n; ++b) {
    // The bone's direction, or its parent's for a bone too short to have one.
    Vec3 d = Vec3::UnitY();
    for (int a = b; a >= 0; a = s.parent[size_t(a)]) {
      const Vec3 v = s.tail.row(a) - s.head.row(a);
      if (v.norm() >= 0.01) {
        d = v.normalized();
        break;
      }
    }
    int enclosed = 0;
    const std::array<Vec3, 4> lines = lines_across(d);
    for (const Vec3& l : lines) enclosed += across(bvh, s.head.row(b).transpose(), l, hits).enclosed;
    out[size_t(b)] = double(enclosed) / lines.size();
  }
  return out;
}

// The torso placed by auto_garment_skeleton (with body_inside: scaled to one height first;
// fit_scale: the centring may scale), then the limbs turned into their tubes and the
// confidences measured; throws as find_garment_skeleton does.
static Embedding place_in(const TriMesh& garment, const TriangleBvh& garment_bvh,
                          const Skeleton& scaled, const InsideTest* body_inside, bool fit_scale) {
  Embedding out;
  try {
    out = auto_garment_skeleton(garment, garment_bvh, scaled, body_inside, fit_scale);
  } catch (const Error& e) {
    // When not one joint lies inside the garment from the front, the limbs may still find it.
    if (e.status != Status::no_overlap) throw;
    out.skeleton = scaled;
  }
  const Parts parts = find_parts(out.skeleton);
  const LimbFitter fitter(garment_bvh, parts.mid_x);
  for (const Limb& limb : parts.limbs) fit_limb(out.skeleton, limb, fitter);
  out.confidence = joint_confidence(garment_bvh, out.skeleton);
  require_torso_or_legs(garment, garment_bvh, out.skeleton, parts, out.confidence);
  out.constrained.assign(size_t(out.skeleton.size()), false);
  for (int b = 0; b < out.skeleton.size(); ++b)
    out.constrained[size_t(b)] = out.confidence[size_t(b)] >= 0.5;
  return out;
}

// The skeleton scaled to the garment's body (made_for; posed as `pose` when given) and placed
// in it; throws as find_garment_skeleton does.
static Embedding place_for(const TriMesh& garment, const TriangleBvh& garment_bvh,
                           const Skeleton& body_skeleton, const InsideTest* body_inside,
                           const SkeletonPose* pose) {
  bool proportioned = false;
  Skeleton scaled = made_for(garment, garment_bvh, body_skeleton, body_inside, pose, proportioned);
  if (pose && proportioned) scaled = pose->on(scaled).posed();
  if (!proportioned) return place_in(garment, garment_bvh, scaled, body_inside, true);
  // Scaled to the garment's body already: centred sideways only. Where that skeleton surrounds
  // no torso or leg bone (a body far from the garment's own, as a big-headed avatar's), the
  // one-height placement is tried before the garment is refused.
  try {
    return place_in(garment, garment_bvh, scaled, nullptr, false);
  } catch (const Error& e) {
    if (e.status != Status::no_overlap) throw;
    return place_in(garment, garment_bvh, body_skeleton, body_inside, true);
  }
}

Embedding find_garment_skeleton(const TriMesh& garment, const TriangleBvh& garment_bvh,
                                const Skeleton& body_skeleton, const InsideTest* body_inside) {
  if (body_skeleton.size() == 0)
    throw Error(Status::invalid_argument, "the body skeleton has no joints");
  if (garment.V.rows() == 0 || garment.F.rows() == 0 || garment_bvh.empty())
    throw Error(Status::degenerate_input, "the garment has no faces");
  // The pose the garment was modelled in, found on the body's own skeleton first (its legs fitted
  // loosely: its hips may sit well off the tubes' axes): where both thighs point forwards (a
  // seated garment), the body's height and lean are measured against the garment posed so
  // (skeleton_pose.h), and the placement starts from that pose.
  std::optional<SkeletonPose> pose;
  const Stance stance = stance_of(body_skeleton);
  // The thighs are found where the hips sit near the tubes' axes: at the body's own height,
  // then taller and shorter (a seated garment made on another body).
  for (const double scale : {1.0, 1.12, 0.9}) {
    if (!body_inside || !stance.found) break;
    BodyProportions sizing;
    sizing.feet = stance.feet;
    sizing.hips_y = stance.joints.hips;
    sizing.legs = sizing.torso = sizing.width = scale;
    const Skeleton sized = scale_skeleton(body_skeleton, sizing);
    const Skeleton legs = legs_fitted(garment_bvh, sized);
    if (!thighs_turned(sized, legs, kPosed)) continue;
    const Skeleton seated = SkeletonPose(sized, legs, true).on(body_skeleton).posed();
    pose = SkeletonPose(body_skeleton, fit_lean(garment, *body_inside, body_skeleton, seated), true);
    break;
  }
  if (!pose) return place_for(garment, garment_bvh, body_skeleton, body_inside, nullptr);
  // A seated placement that surrounds fewer joints than the standing one had its pose found
  // wrongly (thighs turned out of trousers that hang straight).
  const Embedding standing = place_for(garment, garment_bvh, body_skeleton, body_inside, nullptr);
  try {
    Embedding seated = place_for(garment, garment_bvh, body_skeleton, body_inside, &*pose);
    const auto count = [](const Embedding& e) { return std::count(e.constrained.begin(), e.constrained.end(), true); };
    return count(seated) >= count(standing) ? seated : standing;
  } catch (const Error& e) {
    if (e.status != Status::no_overlap) throw;
    return standing;
  }
}

}  // namespace gf
