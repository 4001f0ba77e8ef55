#include "loading_regions.h"

#include <algorithm>
#include <cctype>
#include <cmath>
#include <limits>
#include <optional>
#include <queue>

#include "bvh.h"
#include "mesh_geometry.h"
#include "skeleton_tree.h"

namespace gf {

namespace {

// Torso length (hip-joint midpoint to neck base, along the spine) of the MakeHuman base body,
// on which the band widths below were measured; other bodies scale them by their own length.
constexpr double kBaseTorsoLength = 0.548;
constexpr int kLimbs = 6;
// Shoulder joints below the neck base, as a fraction of the torso length (base: 9.4 cm).
constexpr double kShoulderBelowNeck = 0.172;

enum class Side { none, left, right };
enum class Part { torso, arm, leg, head };

struct BoneName {
  std::string base;   // lowercase, side markers and namespace ("mixamorig:") removed
  Side side = Side::none;
};

// Splits "mixamorig:LeftUpLeg", "upperarm01.L", "Bip01 L Thigh", "upper_arm.R" into tokens
// (separators and lower-to-upper case changes), takes side tokens out, joins the rest.
BoneName parse_bone_name(const std::string& raw) {
  std::string s = raw;
  const size_t ns = s.find_last_of(":|");
  if (ns != std::string::npos) s = s.substr(ns + 1);
  std::vector<std::string> tokens;
  std::string cur;
  for (size_t i = 0; i < s.size(); ++i) {
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (!std::isalnum(c)) {
      if (!cur.empty()) tokens.push_back(cur);
      cur.clear();
      continue;
    }
    if (std::isupper(c) && i > 0 && std::islower(static_cast<unsigned char>(s[i - 1])) &&
        !cur.empty()) {
      tokens.push_back(cur);
      cur.clear();
    }
    cur += char(std::tolower(c));
  }
  if (!cur.empty()) tokens.push_back(cur);
  BoneName out;
  for (std::string t : tokens) {
    if (t == "l" || t == "left") { out.side = Side::left; continue; }
    if (t == "r" || t == "right") { out.side = Side::right; continue; }
    if (t.rfind("left", 0) == 0) { out.side = Side::left; t = t.substr(4); }
    else if (t.rfind("right", 0) == 0) { out.side = Side::right; t = t.substr(5); }
    out.base += t;
  }
  return out;
}

bool contains(const std::string& s, const char* sub) { return s.find(sub) != std::string::npos; }

// "arm", "arm1", "arm01": Mixamo's upper arm ("LeftArm"), not "forearm" or "lowerarm".
bool is_plain(const std::string& s, const char* word) {
  const size_t n = std::char_traits<char>::length(word);
  if (s.compare(0, n, word) != 0) return false;
  for (size_t i = n; i < s.size(); ++i)
    if (!std::isdigit(static_cast<unsigned char>(s[i]))) return false;
  return true;
}

bool is_upper_arm(const std::string& b) {
  return contains(b, "upperarm") || contains(b, "uparm") || is_plain(b, "arm");
}
bool is_upper_leg(const std::string& b) {
  return contains(b, "upperleg") || contains(b, "upleg") || contains(b, "thigh");
}

// The joints that place the regions: hip joints, shoulder joints (upper-arm heads), neck base.
struct Landmarks {
  int hip[2] = {-1, -1};        // bone whose head is the hip joint (0 left = +X, 1 right)
  int shoulder[2] = {-1, -1};   // bone whose head is the shoulder joint
  int neck = -1;                // bone whose head is the neck base
  bool ok() const {
    return hip[0] >= 0 && hip[1] >= 0 && shoulder[0] >= 0 && shoulder[1] >= 0 && neck >= 0;
  }
};

// Hips, shoulders and neck in one tree, the neck above the hips' common ancestor.
bool connected(const Skeleton& s, const Landmarks& lm) {
  const int base = common_ancestor(s, lm.hip[0], lm.neck);
  return base >= 0 && base != lm.neck && common_ancestor(s, lm.hip[1], lm.neck) >= 0 &&
         common_ancestor(s, lm.shoulder[0], lm.neck) >= 0 &&
         common_ancestor(s, lm.shoulder[1], lm.neck) >= 0;
}

Landmarks landmarks_from_names(const Skeleton& s) {
  Landmarks lm;
  if (s.names.size() != size_t(s.size())) return lm;
  for (int b = 0; b < s.size(); ++b) {
    const BoneName n = parse_bone_name(s.names[b]);
    Side side = n.side;
    if (side == Side::none) side = s.head(b, 0) >= 0 ? Side::left : Side::right;
    const int k = side == Side::left ? 0 : 1;
    if (is_upper_arm(n.base) && lm.shoulder[k] < 0) lm.shoulder[k] = b;
    else if (is_upper_leg(n.base) && lm.hip[k] < 0) lm.hip[k] = b;
    else if (n.side == Side::none && contains(n.base, "neck") && lm.neck < 0) lm.neck = b;
  }
  if (!lm.ok() || !connected(s, lm)) return Landmarks{};
  return lm;
}

// Without recognisable names: the legs end in the two lowest joints, one per side; the head is
// the highest joint; the arms end in the most lateral joints on each side (+X is the body's
// left). Hip joints, shoulders and neck base are found along those chains.
Landmarks landmarks_from_geometry(const Skeleton& s) {
  Landmarks lm;
  const int n = s.size();
  const FeetAndTop ends = feet_and_top(s);
  const int* foot = ends.foot;
  const int top = ends.top, pelvis = ends.pelvis;
  int hand[2] = {-1, -1};
  if (pelvis < 0) return lm;
  const Vec3 mid = s.head.row(pelvis);
  // Hip joint: first joint below the pelvis that is a good part of the way out to the foot.
  std::vector<char> in_leg(n, 0);
  for (int k = 0; k < 2; ++k) {
    std::vector<int> path = ancestors(s, foot[k]);   // foot first
    const auto stop = std::find(path.begin(), path.end(), pelvis);
    std::reverse(path.begin(), stop);                              // pelvis' child first
    const double foot_lat = std::abs(s.head(foot[k], 0) - mid.x());
    for (auto it = path.begin(); it != stop; ++it)
      if (std::abs(s.head(*it, 0) - mid.x()) > 0.4 * foot_lat) {
        lm.hip[k] = *it;
        break;
      }
    if (path.begin() != stop) in_leg[path.front()] = 1;
  }
  // Hands: the most lateral joints outside the legs.
  for (int b = 0; b < n; ++b) {
    if (s.parent[b] >= 0 && in_leg[s.parent[b]]) in_leg[b] = 1;
    if (in_leg[b]) continue;
    const int k = s.head(b, 0) >= 0 ? 0 : 1;
    if (hand[k] < 0 || std::abs(s.head(b, 0)) > std::abs(s.head(hand[k], 0))) hand[k] = b;
  }
  if (hand[0] < 0 || hand[1] < 0) return Landmarks{};
  // The arms branch off the head's chain; the neck base is the next joint up that chain.
  const std::vector<int> head_chain = ancestors(s, top);   // top first
  int branch[2] = {-1, -1};
  for (int k = 0; k < 2; ++k) branch[k] = common_ancestor(s, hand[k], top);
  if (branch[0] < 0 || branch[1] < 0) return lm;
  const int chest = std::max(branch[0], branch[1]);   // parents come first: the higher joint
  for (size_t i = 0; i + 1 < head_chain.size(); ++i)
    if (head_chain[i + 1] == chest) lm.neck = head_chain[i];
  if (lm.neck < 0) return Landmarks{};
  // Shoulder joint: first joint of the arm chain clearly outside the torso, lateral by a
  // quarter of the torso's length (the clavicle's head is close to the midline).
  const double torso = (s.head.row(lm.neck) - mid.transpose()).norm();
  for (int k = 0; k < 2; ++k) {
    std::vector<int> path = ancestors(s, hand[k]);
    std::reverse(path.begin(), path.end());
    bool after = false;
    for (int b : path) {
      if (b == branch[k]) { after = true; continue; }
      if (after && std::abs(s.head(b, 0) - s.head(lm.neck, 0)) > 0.25 * torso) {
        lm.shoulder[k] = b;
        break;
      }
    }
  }
  if (!lm.ok() || !connected(s, lm)) return Landmarks{};
  return lm;
}

// Torso axis: the straight line from the hip-joint midpoint to the neck base. project()
// gives the height s along it (0 at the hips, negative below, unbounded) and the foot point.
struct TorsoAxis {
  Vec3 origin, up;
  double length = 0;

  TorsoAxis(const Vec3& hips, const Vec3& neck)
      : origin(hips), up((neck - hips).normalized()), length((neck - hips).norm()) {}
  double project(const Vec3& q, Vec3& foot) const {
    const double s = (q - origin).dot(up);
    foot = origin + s * up;
    return s;
  }
};

Vec3 closest_on_segment(const Vec3& q, const Vec3& a, const Vec3& b) {
  const Vec3 d = b - a;
  const double len2 = d.squaredNorm();
  const double t = len2 > 0 ? std::clamp((q - a).dot(d) / len2, 0.0, 1.0) : 0.0;
  return a + t * d;
}

// Whether section points surround the torso axis (the origin) with no angular gap over 60°.
bool wraps_around(const std::vector<Eigen::Vector2d>& pts) {
  std::vector<double> angle;
  angle.reserve(pts.size());
  for (const auto& p : pts) angle.push_back(std::atan2(p.y(), p.x()));
  std::sort(angle.begin(), angle.end());
  double gap = angle.front() + 2 * M_PI - angle.back();
  for (size_t i = 1; i < angle.size(); ++i) gap = std::max(gap, angle[i] - angle[i - 1]);
  return gap < M_PI / 3;
}

// Perimeter of the 2D convex hull (monotone chain) of pts.
double hull_perimeter(std::vector<Eigen::Vector2d> pts) {
  if (pts.size() < 3) return 0;
  std::sort(pts.begin(), pts.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y();
  });
  auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
  };
  std::vector<Eigen::Vector2d> h(2 * pts.size());
  size_t k = 0;
  for (size_t i = 0; i < pts.size(); ++i) {
    while (k >= 2 && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  for (size_t i = pts.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(h[k - 2], h[k - 1], pts[i]) <= 0) --k;
    h[k++] = pts[i];
  }
  double per = 0;
  for (size_t i = 1; i < k; ++i) per += (h[i] - h[i - 1]).norm();
  return per;
}

// §5.1: t = 1 at the centre, 0 on the border: graph distance (along edges, inside the region)
// to the region's border, normalised per connected piece, then smoothstep. 0 outside.
VecX region_coefficient(const std::vector<char>& mask, const std::vector<int>& adj_start,
                        const std::vector<int>& adj, const MatX3& V) {
  const int n = int(mask.size());
  VecX dist = VecX::Constant(n, std::numeric_limits<double>::infinity());
  using Item = std::pair<double, int>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> queue;
  // The border runs midway along the edges that leave the region, so that a vertex next to it
  // starts at half that edge's length: t does not depend on the mesh's resolution.
  for (int i = 0; i < n; ++i) {
    if (!mask[i]) continue;
    for (int k = adj_start[i]; k < adj_start[i + 1]; ++k)
      if (!mask[adj[k]]) dist[i] = std::min(dist[i], 0.5 * (V.row(i) - V.row(adj[k])).norm());
    if (std::isfinite(dist[i])) queue.emplace(dist[i], i);
  }
  while (!queue.empty()) {
    const auto [d, i] = queue.top();
    queue.pop();
    if (d > dist[i]) continue;
    for (int k = adj_start[i]; k < adj_start[i + 1]; ++k) {
      const int j = adj[k];
      if (!mask[j]) continue;
      const double dj = d + (V.row(i) - V.row(j)).norm();
      if (dj < dist[j]) {
        dist[j] = dj;
        queue.emplace(dj, j);
      }
    }
  }
  // Connected pieces of the region, each normalised by its own maximum.
  VecX t = VecX::Zero(n);
  std::vector<int> piece(n, -1), members;
  for (int seed = 0; seed < n; ++seed) {
    if (!mask[seed] || piece[seed] >= 0) continue;
    members.clear();
    members.push_back(seed);
    piece[seed] = seed;
    double dmax = 0;
    for (size_t m = 0; m < members.size(); ++m) {
      const int i = members[m];
      if (std::isfinite(dist[i])) dmax = std::max(dmax, dist[i]);
      for (int k = adj_start[i]; k < adj_start[i + 1]; ++k) {
        const int j = adj[k];
        if (mask[j] && piece[j] < 0) {
          piece[j] = seed;
          members.push_back(j);
        }
      }
    }
    if (dmax <= 0) continue;
    for (int i : members) {
      const double x = std::isfinite(dist[i]) ? std::clamp(dist[i] / dmax, 0.0, 1.0) : 1.0;
      t[i] = x * x * (3 - 2 * x);
    }
  }
  return t;
}

// Part of each bone: the subtrees of the shoulders are arms, of the hips legs, above the
// neck base the head; everything else (spine, pelvis, clavicles, breasts) is torso. limb_side:
// 0 left, 1 right for arm and leg bones (else -1); limb: 0 torso, 1 head, 2/3 left/right arm,
// 4/5 left/right leg.
void body_parts(const Skeleton& skeleton, const Landmarks& lm, std::vector<Part>& part,
                std::vector<int>& limb_side, std::vector<int>& limb) {
  const int nb = skeleton.size();
  part.assign(nb, Part::torso);
  limb_side.assign(nb, -1);
  for (int b = 0; b < nb; ++b) {
    if (skeleton.parent[b] >= 0) {
      part[b] = part[skeleton.parent[b]];
      limb_side[b] = limb_side[skeleton.parent[b]];
    }
    if (skeleton.parent[b] == lm.neck) part[b] = Part::head;
    for (int side = 0; side < 2; ++side) {
      if (b == lm.shoulder[side]) part[b] = Part::arm, limb_side[b] = side;
      if (b == lm.hip[side]) part[b] = Part::leg, limb_side[b] = side;
    }
  }
  limb.assign(nb, 0);
  for (int b = 0; b < nb; ++b)
    limb[b] = part[b] == Part::torso ? 0 : part[b] == Part::head ? 1
              : (part[b] == Part::arm ? 2 : 4) + limb_side[b];
}

// The bones of a skeleton as segments, with the limb each belongs to (see limb in
// default_loading_regions) and the sphere around it.
struct Bones {
  std::vector<Vec3> head, tail, centre;
  std::vector<double> radius;
  std::vector<int> limb;
};

// The bone a body vertex q (normal n) belongs to: the nearest per limb (torso, head, each
// arm, each leg) among the bones the vertex faces away from (a point of a limb's surface has
// its normal pointing away from that limb's bone). Where two limbs are about as near, the
// first whose bone the vertex sees through the body's inside wins: the side of the chest faces
// the upper arm in an A pose, the belly lies on the thighs in a seated pose, but skin lies
// between them.
int nearest_bone(const Vec3& q, const Vec3& n, const Bones& bones, const TriangleBvh& bvh) {
  const int nb = int(bones.head.size());
  double best[kLimbs], best_any = std::numeric_limits<double>::infinity();
  int bone[kLimbs], any = 0;
  Vec3 foot_of[kLimbs];
  std::fill(best, best + kLimbs, std::numeric_limits<double>::infinity());
  std::fill(bone, bone + kLimbs, -1);
  for (int b = 0; b < nb; ++b) {
    const int g = bones.limb[b];
    // Bound by the bone's enclosing sphere first (most bones are far from most vertices).
    const double lower = std::max(0.0, (q - bones.centre[b]).norm() - bones.radius[b]);
    if (lower * lower >= best[g] && lower * lower >= best_any) continue;
    const Vec3 foot = closest_on_segment(q, bones.head[b], bones.tail[b]);
    const double d = (q - foot).squaredNorm();
    if (d < best_any) best_any = d, any = b;
    if (d < best[g] && n.dot(q - foot) > -0.2 * std::sqrt(d)) best[g] = d, bone[g] = b, foot_of[g] = foot;
  }
  int order[kLimbs];
  for (int g = 0; g < kLimbs; ++g) order[g] = g;
  std::sort(order, order + kLimbs, [&](int x, int y) { return best[x] < best[y]; });
  int nearest = bone[order[0]] >= 0 ? bone[order[0]] : any;
  if (bone[order[1]] >= 0 && best[order[1]] < 4.0 * best[order[0]]) {   // within 2x distance
    for (int c = 0; c < kLimbs && bone[order[c]] >= 0 && best[order[c]] < 4.0 * best[order[0]]; ++c) {
      const Vec3 d = foot_of[order[c]] - q;
      const double len = d.norm();
      if (len < 2e-3) { nearest = bone[order[c]]; break; }
      const Vec3 u = d / len;
      if (bvh.raycast(q + 1e-3 * u, u, len - 1e-3).triangle < 0) {
        nearest = bone[order[c]];
        break;
      }
    }
  }
  return nearest;
}

// The level (height along the torso axis, s) of the narrowest torso section between the hips
// and the chest. Sections are exact (edges of torso triangles crossing the level), their girth
// the convex hull's perimeter, as a tape measure would take it. lat, fwd: coordinates across
// the axis; k: metres on the base body to this body.
double waist_level(const MatX3i& F, const VecX& s, const VecX& lat, const VecX& fwd,
                   const std::vector<char>& torso_vertex, double torso_len, double k) {
  double s_waist = 0.3 * torso_len, best_girth = std::numeric_limits<double>::infinity();
  const double lo = 0.15 * torso_len, hi = 0.43 * torso_len;
  std::vector<int> band;   // torso triangles that reach into [lo, hi]
  for (int f = 0; f < F.rows(); ++f) {
    double smin = s[F(f, 0)], smax = smin;
    bool torso = true;
    for (int c = 0; c < 3; ++c) {
      smin = std::min(smin, s[F(f, c)]);
      smax = std::max(smax, s[F(f, c)]);
      torso = torso && torso_vertex[F(f, c)];
    }
    if (torso && smax >= lo && smin <= hi) band.push_back(f);
  }
  std::vector<Eigen::Vector2d> pts;
  for (double level = lo; level <= hi; level += 0.005 * k) {
    pts.clear();
    for (int f : band)
      for (int c = 0; c < 3; ++c) {
        const int i = F(f, c), j = F(f, (c + 1) % 3);
        if ((s[i] < level) == (s[j] < level)) continue;
        const double w = (level - s[i]) / (s[j] - s[i]);
        pts.emplace_back(lat[i] + w * (lat[j] - lat[i]), fwd[i] + w * (fwd[j] - fwd[i]));
      }
    if (pts.size() < 8 || !wraps_around(pts)) continue;   // open: the crease of a bent hip
    const double g = hull_perimeter(pts);
    if (g < best_girth) {
      best_girth = g;
      s_waist = level;
    }
  }
  return s_waist;
}

}  // namespace

std::vector<LoadingRegion> default_loading_regions(const TriMesh& body, const Skeleton& skeleton,
                                                   const TriangleBvh* body_bvh) {
  const int nv = int(body.V.rows()), nb = skeleton.size();
  if (nv == 0 || body.F.rows() == 0)
    throw Error(Status::invalid_argument, "loading regions need a body mesh with triangles");
  if (skeleton.head.rows() != nb || skeleton.tail.rows() != nb)
    throw Error(Status::invalid_argument, "skeleton head/tail rows do not match its bone count");
  for (int b = 0; b < nb; ++b)
    if (skeleton.parent[b] >= b || skeleton.parent[b] < -1)
      throw Error(Status::invalid_argument, "skeleton parents must come before their children");
  if (body.F.minCoeff() < 0 || body.F.maxCoeff() >= nv)
    throw Error(Status::invalid_argument, "body face indices are out of range");
  if (!body.V.allFinite() || !skeleton.head.allFinite() || !skeleton.tail.allFinite())
    throw Error(Status::invalid_argument, "body or skeleton positions are not finite");

  Landmarks lm = landmarks_from_names(skeleton);
  if (!lm.ok()) lm = landmarks_from_geometry(skeleton);
  if (!lm.ok())
    throw Error(Status::degenerate_input,
                "cannot find hips, spine, neck and shoulders in the body skeleton for the default "
                "loading regions");

  std::vector<Part> part;
  std::vector<int> limb_side, limb;
  body_parts(skeleton, lm, part, limb_side, limb);
  std::optional<TriangleBvh> own_bvh;
  if (!body_bvh) own_bvh.emplace(body);
  const TriangleBvh& bvh = body_bvh ? *body_bvh : *own_bvh;

  const Vec3 hip_l = skeleton.head.row(lm.hip[0]), hip_r = skeleton.head.row(lm.hip[1]);
  const Vec3 sh_l = skeleton.head.row(lm.shoulder[0]), sh_r = skeleton.head.row(lm.shoulder[1]);
  const Vec3 neck = skeleton.head.row(lm.neck);
  // Torso axis: a straight line from the hip-joint midpoint to the neck base. The spine's own
  // joints follow the lumbar curve, whose tilt would slant the bands; the bands are level
  // sections of the torso.
  if (!((neck - 0.5 * (hip_l + hip_r)).norm() > 1e-6))
    throw Error(Status::degenerate_input, "the body skeleton's neck base coincides with its hips");
  const TorsoAxis axis(0.5 * (hip_l + hip_r), neck);
  const double torso_len = axis.length;
  const double k = torso_len / kBaseTorsoLength;   // metres on the base body -> this body

  // Lateral axis: the body's left, from the shoulder joints (across the chest).
  auto lateral_axis = [&](const Vec3& u) {
    Vec3 a = (sh_l - sh_r) - (sh_l - sh_r).dot(u) * u;
    if (a.norm() < 1e-9) a = Vec3::UnitX() - u.x() * u;
    return Vec3(a.normalized());
  };
  // Shoulder level: fixed below the neck base (the shoulder joints rise and fall with the
  // arms: raising them by 40° lifts them by 3 cm), lateral extent from the shoulder joints.
  const double s_sh = torso_len * (1.0 - kShoulderBelowNeck);
  const Vec3 lateral = lateral_axis(axis.up);
  double x_sh = 0;
  {
    Vec3 fl, fr;
    axis.project(sh_l, fl);
    axis.project(sh_r, fr);
    x_sh = 0.5 * (std::abs((sh_l - fl).dot(lateral)) + std::abs((sh_r - fr).dot(lateral)));
  }

  // Thigh directions (hip joint towards the knee), for leg vertices near the hips.
  Vec3 thigh_dir[2];
  for (int side = 0; side < 2; ++side) {
    const Vec3 hip = skeleton.head.row(lm.hip[side]);
    Vec3 far = skeleton.tail.row(lm.hip[side]);
    // Follow the chain down to about the knee (the first thigh bone may be short and tilted).
    for (int b = lm.hip[side] + 1; b < nb && (far - hip).norm() < 0.4 * torso_len; ++b)
      if (part[b] == Part::leg && limb_side[b] == side &&
          (Vec3(skeleton.head.row(b)) - far).norm() < 1e-6)
        far = skeleton.tail.row(b);
    thigh_dir[side] = (far - hip).norm() > 1e-9 ? Vec3((far - hip).normalized()) : Vec3(-Vec3::UnitY());
  }

  Bones bones;
  bones.limb = limb;
  bones.head.resize(nb), bones.tail.resize(nb), bones.centre.resize(nb), bones.radius.resize(nb);
  for (int b = 0; b < nb; ++b) {
    bones.head[b] = skeleton.head.row(b);
    bones.tail[b] = skeleton.tail.row(b);
    bones.centre[b] = 0.5 * (bones.head[b] + bones.tail[b]);
    bones.radius[b] = 0.5 * (bones.tail[b] - bones.head[b]).norm();
  }

  // Per vertex: nearest bone, height along the torso axis, coordinates across it.
  const MatX3 N = vertex_normals(body.V, body.F);
  std::vector<int> nearest(nv, 0);
  VecX s(nv), s_axis(nv), lat(nv), up_dot(nv), fwd(nv);
  for (int i = 0; i < nv; ++i) {
    const Vec3 q = body.V.row(i);
    nearest[i] = nearest_bone(q, N.row(i), bones, bvh);
    Vec3 foot;
    s[i] = axis.project(q, foot);
    lat[i] = (q - foot).dot(lateral);
    fwd[i] = (q - foot).dot(lateral.cross(axis.up));
    up_dot[i] = N.row(i).dot(axis.up);
    s_axis[i] = s[i];
    const Part p = part[nearest[i]];
    if (p == Part::leg) {
      // On the thighs, height below the hip joint along the thigh (pose independent).
      const int side = limb_side[nearest[i]];
      s[i] = -(q - Vec3(skeleton.head.row(lm.hip[side]))).dot(thigh_dir[side]);
    }
  }
  auto is = [&](int i, Part p) { return part[nearest[i]] == p; };

  // Waist: the narrowest torso section between the hips and the chest (§5.1's waist band).
  std::vector<char> torso_vertex(nv);
  for (int i = 0; i < nv; ++i) torso_vertex[i] = is(i, Part::torso);
  const double s_waist = waist_level(body.F, s, lat, fwd, torso_vertex, torso_len, k);
  const double s_hips = -0.05 * k;   // widest part of the pelvis, 5 cm below the hip joints

  std::vector<char> shoulders(nv, 0), upper(nv, 0), waist(nv, 0), hips(nv, 0);
  for (int i = 0; i < nv; ++i) {
    const bool torso = is(i, Part::torso);
    const bool shoulder_bone = nearest[i] == lm.shoulder[0] || nearest[i] == lm.shoulder[1];
    shoulders[i] = (torso || shoulder_bone) && up_dot[i] > 0.3 && s[i] > s_sh - 0.02 * k &&
                   s[i] < torso_len + 0.03 * k && std::abs(lat[i]) > 0.04 * k &&
                   std::abs(lat[i]) < x_sh + 0.04 * k;
    upper[i] = torso && s[i] >= s_sh - 0.10 * k && s[i] < s_sh - 0.02 * k;
    waist[i] = torso && std::abs(s[i] - s_waist) < 0.03 * k;
    // On the legs, both heights must agree: in a seated pose the thighs' tops are near the
    // hip joints along the thigh but above them along the torso.
    hips[i] = std::abs(s[i] - s_hips) < 0.04 * k &&
              (torso || (is(i, Part::leg) && std::abs(s_axis[i] - s_hips) < 0.08 * k));
  }

  // Vertex adjacency (CSR) for the graph distances.
  std::vector<int> adj_start(nv + 1, 0), adj;
  {
    const auto edges = mesh_edges(body.F);
    for (const auto& e : edges) ++adj_start[e[0] + 1], ++adj_start[e[1] + 1];
    for (int i = 0; i < nv; ++i) adj_start[i + 1] += adj_start[i];
    adj.resize(adj_start[nv]);
    std::vector<int> fill(adj_start.begin(), adj_start.end() - 1);
    for (const auto& e : edges) adj[fill[e[0]]++] = e[1], adj[fill[e[1]]++] = e[0];
  }
  std::vector<LoadingRegion> out;
  auto add = [&](const char* name, const std::vector<char>& mask) {
    LoadingRegion r;
    r.name = name;
    r.t = region_coefficient(mask, adj_start, adj, body.V);
    for (int i = 0; i < nv; ++i)
      if (mask[i]) r.vertices.push_back(i);
    out.push_back(std::move(r));
  };
  add("shoulders", shoulders);
  add("upper_back", upper);
  add("waist", waist);
  add("hips", hips);
  return out;
}

VecX combine_regions(const std::vector<LoadingRegion>& regions, int body_vertex_count) {
  if (body_vertex_count < 0)
    throw Error(Status::invalid_argument, "body vertex count must not be negative");
  VecX t = VecX::Zero(body_vertex_count);
  for (const auto& r : regions) {
    if (r.t.size() != body_vertex_count)
      throw Error(Status::invalid_argument,
                  "loading region '" + r.name + "' does not have one coefficient per body vertex");
    t = t.cwiseMax(r.t.cwiseMax(0.0).cwiseMin(1.0));
  }
  return t;
}

}  // namespace gf
