#include "skeleton_embed.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace gf {

namespace {

constexpr double kSameJoint_m = 1e-3;  // heads (and a tail and a head) this close are one joint

void check_skeleton(const Skeleton& s, const char* what) {
  const int n = s.size();
  if (s.head.rows() != n || s.tail.rows() != n)
    throw Error(Status::invalid_argument,
                std::string(what) + ": heads, tails and parents differ in count");
  for (int i = 0; i < n; ++i)
    if (s.parent[size_t(i)] >= i || s.parent[size_t(i)] < -1)
      throw Error(Status::invalid_argument,
                  std::string(what) + ": joint " + std::to_string(i) +
                      " has a parent that does not come before it");
  if (!s.head.allFinite() || !s.tail.allFinite())
    throw Error(Status::invalid_argument, std::string(what) + " has non-finite positions");
}

// Joints of the skeleton: bone heads merged when they coincide (within kSameJoint_m) both in
// the guess and in the body skeleton, with the bone tree's adjacency between them.
struct JointGraph {
  std::vector<int> joint_of_bone;        // bone -> joint
  std::vector<int> first_bone;           // joint -> a bone whose head it is
  std::vector<std::vector<int>> parents;   // joint -> joints of its bones' parents
  std::vector<std::vector<int>> children;  // joint -> joints of its bones' children
  int size() const { return int(first_bone.size()); }
};

JointGraph make_joint_graph(const Skeleton& guess, const Skeleton& body) {
  JointGraph g;
  const int n = guess.size();
  g.joint_of_bone.assign(size_t(n), -1);
  for (int b = 0; b < n; ++b) {
    for (int j = 0; j < g.size() && g.joint_of_bone[size_t(b)] < 0; ++j) {
      const int o = g.first_bone[size_t(j)];
      if ((guess.head.row(b) - guess.head.row(o)).norm() < kSameJoint_m &&
          (body.head.row(b) - body.head.row(o)).norm() < kSameJoint_m)
        g.joint_of_bone[size_t(b)] = j;
    }
    if (g.joint_of_bone[size_t(b)] < 0) {
      g.joint_of_bone[size_t(b)] = g.size();
      g.first_bone.push_back(b);
    }
  }
  g.parents.resize(size_t(g.size()));
  g.children.resize(size_t(g.size()));
  auto add = [](std::vector<int>& v, int x) {
    if (std::find(v.begin(), v.end(), x) == v.end()) v.push_back(x);
  };
  for (int b = 0; b < n; ++b) {
    const int p = guess.parent[size_t(b)];
    if (p < 0) continue;
    const int jb = g.joint_of_bone[size_t(b)], jp = g.joint_of_bone[size_t(p)];
    if (jb == jp) continue;  // a zero-length link
    add(g.children[size_t(jp)], jb);
    add(g.parents[size_t(jb)], jp);
  }
  return g;
}

// The joint lies inside G along its line: hits on both sides (hits are sorted by t).
bool between_hits(const std::vector<RayHit>& hits) {
  return !hits.empty() && hits.front().t <= 0 && hits.back().t >= 0;
}

// Depth along the line of a joint: the nearest hit on each side when the joint lies between
// hits, else the mean of all hits (§4.1). keep_inside leaves a joint between hits where it is.
double embedded_depth(const std::vector<RayHit>& hits, bool keep_inside) {
  double before = -std::numeric_limits<double>::infinity();
  double after = std::numeric_limits<double>::infinity();
  double sum = 0;
  for (const RayHit& h : hits) {
    sum += h.t;
    if (h.t <= 0) before = std::max(before, h.t);
    if (h.t >= 0) after = std::min(after, h.t);
  }
  if (std::isfinite(before) && std::isfinite(after))
    return keep_inside ? 0.0 : 0.5 * (before + after);
  return sum / double(hits.size());
}

// How a free joint was placed from a constrained neighbour j (§4.1):
// J_i = s R (J^H_i - J^H_j) + J^G_j; leaf tails of its bones follow the same map.
struct Placement {
  int anchor = -1;                 // j; -1: not placed by the rule
  double scale = 1;
  Eigen::Matrix3d rotation = Eigen::Matrix3d::Identity();
};

// The smallest rotation taking the direction of a to the direction of b (R_jk of §4.1).
Eigen::Matrix3d rotation_between(const Vec3& a, const Vec3& b) {
  const Vec3 u = a.normalized(), v = b.normalized();
  const Vec3 c = u.cross(v);
  const double d = u.dot(v);
  if (d < -1 + 1e-12) {  // opposite: half a turn about any axis perpendicular to u
    Vec3 axis = u.cross(Vec3::UnitX());
    if (axis.norm() < 1e-6) axis = u.cross(Vec3::UnitY());
    axis.normalize();
    return 2.0 * axis * axis.transpose() - Eigen::Matrix3d::Identity();
  }
  Eigen::Matrix3d k;
  k << 0, -c.z(), c.y(), c.z(), 0, -c.x(), -c.y(), c.x(), 0;
  return Eigen::Matrix3d::Identity() + k + k * k / (1.0 + d);
}

// Horizontal cross-sections of G: the x-interval around x of the points (x', y) whose
// front-view line hits G, from the triangles that cross the plane at y. Triangles are bucketed
// in horizontal slabs so that a query visits only those near its height.
class CrossSections {
 public:
  explicit CrossSections(const TriMesh& g) : g_(g) {
    y0_ = g.V.col(1).minCoeff();
    const double extent = g.V.col(1).maxCoeff() - y0_;
    slabs_ = std::clamp(int(std::sqrt(double(g.F.rows()))), 1, 256);
    dy_ = std::max(extent, 1e-9) / slabs_;
    start_.assign(size_t(slabs_) + 1, 0);
    auto range = [&](int f, int& a, int& b) {
      double lo = g.V(g.F(f, 0), 1), hi = lo;
      for (int k = 1; k < 3; ++k) {
        lo = std::min(lo, g.V(g.F(f, k), 1));
        hi = std::max(hi, g.V(g.F(f, k), 1));
      }
      a = slab(lo);
      b = slab(hi);
    };
    for (int f = 0, a, b; f < g.F.rows(); ++f) {
      range(f, a, b);
      for (int k = a; k <= b; ++k) ++start_[size_t(k) + 1];
    }
    for (int k = 0; k < slabs_; ++k) start_[size_t(k) + 1] += start_[size_t(k)];
    faces_.resize(size_t(start_.back()));
    std::vector<int> fill(start_.begin(), start_.end() - 1);
    for (int f = 0, a, b; f < g.F.rows(); ++f) {
      range(f, a, b);
      for (int k = a; k <= b; ++k) faces_[size_t(fill[size_t(k)]++)] = f;
    }
  }

  bool around(double x, double y, double& lo, double& hi) const {
    if (y < y0_ || y > y0_ + dy_ * slabs_) return false;
    const int k = slab(y);
    spans_.clear();
    for (int i = start_[size_t(k)]; i < start_[size_t(k) + 1]; ++i) {
      const int f = faces_[size_t(i)];
      double a = std::numeric_limits<double>::infinity(), b = -a;
      for (int e = 0; e < 3; ++e) {
        const Vec3 p = g_.V.row(g_.F(f, e)), q = g_.V.row(g_.F(f, (e + 1) % 3));
        if (p.y() == y) {
          a = std::min(a, p.x());
          b = std::max(b, p.x());
        } else if ((p.y() - y) * (q.y() - y) < 0) {
          const double xc = p.x() + (y - p.y()) / (q.y() - p.y()) * (q.x() - p.x());
          a = std::min(a, xc);
          b = std::max(b, xc);
        }
      }
      if (a <= b) spans_.emplace_back(a, b);
    }
    std::sort(spans_.begin(), spans_.end());
    // Merge into intervals; keep the one holding x.
    const double tol = 1e-6;
    size_t i = 0;
    while (i < spans_.size()) {
      const double cur_lo = spans_[i].first;
      double cur_hi = spans_[i].second;
      for (++i; i < spans_.size() && spans_[i].first <= cur_hi + tol; ++i)
        cur_hi = std::max(cur_hi, spans_[i].second);
      if (cur_lo - tol <= x && x <= cur_hi + tol) {
        lo = cur_lo;
        hi = cur_hi;
        return true;
      }
    }
    return false;
  }

 private:
  int slab(double y) const { return std::clamp(int((y - y0_) / dy_), 0, slabs_ - 1); }
  const TriMesh& g_;
  double y0_ = 0, dy_ = 1;
  int slabs_ = 1;
  std::vector<int> start_, faces_;
  mutable std::vector<std::pair<double, double>> spans_;
};

}  // namespace

Embedding embed_skeleton(const TriangleBvh& garment_bvh, const Skeleton& guess,
                         const Skeleton& body_skeleton, const Vec3& view_dir,
                         const EmbedOptions& options) {
  check_skeleton(guess, "garment skeleton");
  check_skeleton(body_skeleton, "body skeleton");
  if (guess.size() != body_skeleton.size() || guess.parent != body_skeleton.parent)
    throw Error(Status::invalid_argument,
                "the garment skeleton must have the joints and parents of the body skeleton");
  if (!view_dir.allFinite() || view_dir.norm() < 1e-12)
    throw Error(Status::invalid_argument, "the view direction must be a non-zero vector");
  if (garment_bvh.empty())
    throw Error(Status::no_overlap, "the garment is empty: no joint can be embedded");
  const Vec3 dir = view_dir.normalized();
  const JointGraph graph = make_joint_graph(guess, body_skeleton);
  const int nj = graph.size();

  MatX3 guess_pos(nj, 3), body_pos(nj, 3), garment_pos(nj, 3);
  for (int j = 0; j < nj; ++j) {
    guess_pos.row(j) = guess.head.row(graph.first_bone[size_t(j)]);
    body_pos.row(j) = body_skeleton.head.row(graph.first_bone[size_t(j)]);
  }

  // §4.1: a joint whose line hits G is constrained and moves along the line.
  std::vector<char> line_hit(size_t(nj), 0), placed(size_t(nj), 0);
  std::vector<RayHit> hits;
  int n_hit = 0;
  for (int j = 0; j < nj; ++j) {
    const Vec3 p = guess_pos.row(j);
    garment_bvh.line_hits(p, dir, hits);
    if (hits.empty() || (options.require_inside && !between_hits(hits))) continue;
    garment_pos.row(j) = (p + embedded_depth(hits, options.keep_inside_depth) * dir).transpose();
    line_hit[size_t(j)] = placed[size_t(j)] = 1;
    ++n_hit;
  }
  if (n_hit == 0)
    throw Error(Status::no_overlap,
                "no joint of the garment skeleton lies in front of the garment along the view "
                "direction: move the skeleton over the garment");

  // Free joints, in waves from the constrained ones (§4.1), each wave using only joints
  // placed before it. A tree is covered in at most nj waves.
  std::vector<Placement> how(static_cast<size_t>(nj));
  auto neighbours = [&](int j) {
    std::vector<int> v = graph.parents[size_t(j)];
    v.insert(v.end(), graph.children[size_t(j)].begin(), graph.children[size_t(j)].end());
    return v;
  };
  auto is_parent_of = [&](int a, int b) {  // a is a parent joint of b
    const auto& p = graph.parents[size_t(b)];
    return std::find(p.begin(), p.end(), a) != p.end();
  };
  for (int wave = 0; wave < nj; ++wave) {
    std::vector<std::pair<int, Placement>> next;
    for (int i = 0; i < nj; ++i) {
      if (placed[size_t(i)]) continue;
      // Best (j, k): j a placed neighbour of i; k a placed neighbour of j, preferably on the far
      // side of j from i (continuing the chain), with the longest body bone j-k.
      int best_j = -1, best_k = -1;
      double best_score = -1;
      for (int j : neighbours(i)) {
        if (!placed[size_t(j)]) continue;
        if (best_j < 0) best_j = j;
        for (int k : neighbours(j)) {
          if (k == i || !placed[size_t(k)]) continue;
          const double len_h = (body_pos.row(k) - body_pos.row(j)).norm();
          const double len_g = (garment_pos.row(k) - garment_pos.row(j)).norm();
          if (len_h < kSameJoint_m || len_g < kSameJoint_m) continue;
          const bool chain = is_parent_of(j, i) ? is_parent_of(k, j) : is_parent_of(j, k);
          const double score = len_h + (chain ? 1e3 : 0.0);
          if (score > best_score) {
            best_score = score;
            best_j = j;
            best_k = k;
          }
        }
      }
      if (best_j < 0) continue;
      Placement pl;
      pl.anchor = best_j;
      if (best_k >= 0) {
        const Vec3 vh = body_pos.row(best_k) - body_pos.row(best_j);
        const Vec3 vg = garment_pos.row(best_k) - garment_pos.row(best_j);
        pl.scale = vg.norm() / vh.norm();
        pl.rotation = rotation_between(vh, vg);
      }
      next.emplace_back(i, pl);
    }
    if (next.empty()) break;
    for (const auto& [i, pl] : next) {
      const Vec3 hj = body_pos.row(pl.anchor), gj = garment_pos.row(pl.anchor);
      const Vec3 hi = body_pos.row(i);
      garment_pos.row(i) = (pl.scale * (pl.rotation * (hi - hj)) + gj).transpose();
      how[size_t(i)] = pl;
      placed[size_t(i)] = 1;
    }
  }
  // Joints of a tree with no constrained joint at all: moved by the mean shift of the rest.
  Vec3 mean_shift = Vec3::Zero();
  for (int j = 0; j < nj; ++j)
    if (line_hit[size_t(j)]) mean_shift += (garment_pos.row(j) - guess_pos.row(j)).transpose();
  mean_shift /= double(n_hit);
  for (int j = 0; j < nj; ++j)
    if (!placed[size_t(j)]) garment_pos.row(j) = guess_pos.row(j) + mean_shift.transpose();

  Embedding out;
  out.skeleton = guess;
  out.constrained.assign(size_t(guess.size()), false);
  for (int b = 0; b < guess.size(); ++b) {
    const int j = graph.joint_of_bone[size_t(b)];
    out.skeleton.head.row(b) = garment_pos.row(j);
    out.constrained[size_t(b)] = line_hit[size_t(j)] != 0;
  }
  // Tails: a tail at a joint (a child's head, or any head) follows it; a leaf tail moves with
  // its head: by the same map as a free head, else rigidly.
  for (int b = 0; b < guess.size(); ++b) {
    const Vec3 tail = guess.tail.row(b);
    int at = -1;
    for (int c = b + 1; c < guess.size() && at < 0; ++c)
      if (guess.parent[size_t(c)] == b &&
          (guess.head.row(c).transpose() - tail).norm() < kSameJoint_m)
        at = graph.joint_of_bone[size_t(c)];
    for (int j = 0; j < nj && at < 0; ++j)
      if ((guess_pos.row(j).transpose() - tail).norm() < kSameJoint_m) at = j;
    if (at >= 0) {
      out.skeleton.tail.row(b) = garment_pos.row(at);
      continue;
    }
    const int j = graph.joint_of_bone[size_t(b)];
    const Placement& pl = how[size_t(j)];
    if (pl.anchor >= 0) {
      const Vec3 hj = body_pos.row(pl.anchor), gj = garment_pos.row(pl.anchor);
      const Vec3 th = body_skeleton.tail.row(b);
      out.skeleton.tail.row(b) = (pl.scale * (pl.rotation * (th - hj)) + gj).transpose();
    } else {
      out.skeleton.tail.row(b) = tail.transpose() + (garment_pos.row(j) - guess_pos.row(j));
    }
  }
  return out;
}

double garment_body_height(const TriMesh& garment, const InsideTest& body_inside, const Vec3& feet) {
  constexpr int kScaleSamples = 150;    // garment vertices probed (an even stride)
  constexpr double kMinHeight = 0.75, kMaxHeight = 1.3, kHeightStep = 0.05;
  constexpr double kMinGirth = 0.7, kMaxGirth = 1.4, kGirthStep = 0.05;
  constexpr double kReach_m = 0.05;     // distances are clamped here (loose parts, far misses)
  constexpr double kInsideCost = 3.0;   // cloth inside the body is worse than cloth off it
  // Another height must fit clearly better, and differ by more than the spread measured on
  // garments against the body they were made on (up to 2.5 %).
  constexpr double kClearGain = 0.9, kMinChange = 0.04;
  const int n = int(garment.V.rows());
  const int stride = std::max(1, n / kScaleSamples);
  // Cost of the body scaled about the feet by `girth` across and `height` along its height: the
  // mean clamped distance of G to it, inside counted kInsideCost times. The scaled body's
  // distance at g is about min(girth, height) times the body's at the unscaled point. Girth is
  // a nuisance here (garments are made loose or tight): each height takes its best girth.
  auto cost = [&](double girth, double height) {
    const Vec3 inverse(1 / girth, 1 / height, 1 / girth);
    const double metric = std::min(girth, height);
    double sum = 0;
    int count = 0;
    for (int i = 0; i < n; i += stride) {
      const Vec3 g = garment.V.row(i);
      const Vec3 q = feet + (g - feet).cwiseProduct(inverse);
      const double d = metric * body_inside.signed_distance(q, nullptr, kReach_m / metric);
      sum += d < 0 ? kInsideCost * std::min(-d, kReach_m) : std::min(d, kReach_m);
      ++count;
    }
    return count ? sum / count : 0.0;
  };
  // Best girth for a height by descent from `girth` (the best of a nearby height: the best
  // girth changes slowly with height), in steps of kGirthStep, then half a step either way.
  auto best_girth_cost = [&](double height, double& girth) {
    double best = cost(girth, height);
    for (const double dir : {1.0, -1.0})
      for (double w = girth + dir * kGirthStep; w >= kMinGirth - 1e-9 && w <= kMaxGirth + 1e-9;
           w += dir * kGirthStep) {
        const double c = cost(w, height);
        if (!(c < best)) break;
        best = c, girth = w;
      }
    for (const double w : {girth - kGirthStep / 2, girth + kGirthStep / 2}) {
      const double c = cost(w, height);
      if (c < best) best = c, girth = w;
    }
    return best;
  };
  // The body's own height first, its girth from a coarse scan.
  double own_girth = 1.0, own_scan = std::numeric_limits<double>::infinity();
  for (double w = kMinGirth; w <= kMaxGirth + 1e-9; w += 2 * kGirthStep) {
    const double c = cost(w, 1.0);
    if (c < own_scan) own_scan = c, own_girth = w;
  }
  const double own = best_girth_cost(1.0, own_girth);
  // Heights from the body's own outwards (each starts from its neighbour's girth), then
  // halving steps around the best.
  double best = own, best_height = 1.0, best_girth = own_girth;
  for (const double dir : {1.0, -1.0}) {
    double girth = own_girth;
    for (double h = 1.0 + dir * kHeightStep; h >= kMinHeight - 1e-9 && h <= kMaxHeight + 1e-9;
         h += dir * kHeightStep) {
      const double c = best_girth_cost(h, girth);
      if (c < best) best = c, best_height = h, best_girth = girth;
    }
  }
  for (double step = kHeightStep / 2; step > 0.005; step /= 2) {
    const double centre = best_height;
    for (const double h : {centre - step, centre + step}) {
      double girth = best_girth;
      const double c = best_girth_cost(h, girth);
      if (c < best) best = c, best_height = h, best_girth = girth;
    }
  }
  return best < kClearGain * own && std::abs(best_height - 1) > kMinChange ? best_height : 1.0;
}

Embedding auto_garment_skeleton(const TriMesh& garment, const TriangleBvh& garment_bvh,
                                const Skeleton& input_skeleton, const InsideTest* body_inside,
                                bool fit_scale) {
  check_skeleton(input_skeleton, "body skeleton");
  Skeleton body_skeleton = input_skeleton;
  if (body_inside && input_skeleton.size() > 0 && garment.V.rows() > 0) {
    // Made on a body of another height: scale the copy about the feet first.
    Vec3 feet = Vec3::Zero();
    double floor_y = std::numeric_limits<double>::infinity();
    for (int b = 0; b < input_skeleton.size(); ++b) {
      feet += 0.5 * (input_skeleton.head.row(b) + input_skeleton.tail.row(b)).transpose();
      floor_y = std::min({floor_y, input_skeleton.head(b, 1), input_skeleton.tail(b, 1)});
    }
    feet /= double(input_skeleton.size());
    feet.y() = floor_y;
    const double h = garment_body_height(garment, *body_inside, feet);
    for (int b = 0; b < body_skeleton.size(); ++b) {
      body_skeleton.head.row(b) = (feet + h * (Vec3(input_skeleton.head.row(b)) - feet)).transpose();
      body_skeleton.tail.row(b) = (feet + h * (Vec3(input_skeleton.tail.row(b)) - feet)).transpose();
    }
  }
  if (body_skeleton.size() == 0)
    throw Error(Status::invalid_argument, "the body skeleton has no joints");
  if (garment.V.rows() == 0 || garment.F.rows() == 0 || garment_bvh.empty())
    throw Error(Status::degenerate_input, "the garment has no faces");
  const Vec3 front(0, 0, -1);  // looking at the body's front, which faces +Z
  EmbedOptions options;
  options.keep_inside_depth = true;
  options.require_inside = true;
  const JointGraph graph = make_joint_graph(body_skeleton, body_skeleton);
  const int nj = graph.size();
  MatX3 joints(nj, 3);
  for (int j = 0; j < nj; ++j)
    joints.row(j) = body_skeleton.head.row(graph.first_bone[size_t(j)]);
  const double floor_y = joints.col(1).minCoeff();
  const double height = std::max(1e-3, joints.col(1).maxCoeff() - floor_y);

  // Sample joints: those whose bones run within 50 degrees of vertical in the front view, so
  // that their horizontal cross-section is a slice through a tube around them (torso, sleeve,
  // leg), and that lie inside G along their front-view line.
  const double kCos50 = 0.6427876096865394;
  std::vector<int> sample_joints;
  std::vector<RayHit> hits;
  for (int j = 0; j < nj; ++j) {
    int bones = 0;
    bool upright = true;
    auto check = [&](int a, int b) {
      const Eigen::Vector2d d(joints(b, 0) - joints(a, 0), joints(b, 1) - joints(a, 1));
      if (d.norm() < 0.02) return;
      ++bones;
      if (std::abs(d.y()) < kCos50 * d.norm()) upright = false;
    };
    for (int p : graph.parents[size_t(j)]) check(p, j);
    for (int c : graph.children[size_t(j)]) check(j, c);
    if (bones > 0 && upright) sample_joints.push_back(j);
  }

  // Placement p' = (ox + s (x - ox) + t, floor + s (y - floor), z): a uniform scale about the
  // feet (bodies stand on their lowest joint) and a sideways shift.
  const CrossSections sections(garment);
  auto place = [&](const Vec3& p, double s, double t, double ox) {
    return Vec3(ox + s * (p.x() - ox) + t, floor_y + s * (p.y() - floor_y), p.z());
  };
  struct Sample {
    double x, target, width;
  };
  // Each sample's target: the centre of G's horizontal cross-section around it.
  auto samples_at = [&](double s, double t, double ox, int* inside_count) {
    std::vector<Sample> out;
    int inside = 0;
    for (int j : sample_joints) {
      const Vec3 p = place(joints.row(j).transpose(), s, t, ox);
      garment_bvh.line_hits(p, front, hits);
      if (!between_hits(hits)) continue;
      ++inside;
      double lo, hi;
      if (sections.around(p.x(), p.y(), lo, hi))
        out.push_back({joints(j, 0), 0.5 * (lo + hi), hi - lo});
    }
    if (inside_count) *inside_count = inside;
    return out;
  };
  // Robust residuals: a sample far from its section's centre (a shoulder whose section spans
  // the chest and both sleeves) is left out.
  auto accepted = [](const Sample& q, double xp) {
    return std::abs(q.target - xp) < std::max(0.03, 0.25 * q.width);
  };
  auto rms = [&](const std::vector<Sample>& samples, double s, double t, double ox) {
    double sum = 0;
    int n = 0;
    for (const Sample& q : samples) {
      const double xp = ox + s * (q.x - ox) + t;
      if (!accepted(q, xp)) continue;
      sum += (q.target - xp) * (q.target - xp);
      ++n;
    }
    return n > 0 ? std::sqrt(sum / n) : 0.0;
  };

  int inside_identity = 0;
  const double rms_identity = rms(samples_at(1, 0, 0, &inside_identity), 1, 0, 0);
  double s = 1, t = 0, ox = 0;
  for (int iter = 0; iter < 5; ++iter) {
    std::vector<const Sample*> use;
    const std::vector<Sample> samples = samples_at(s, t, ox, nullptr);
    for (const Sample& q : samples)
      if (accepted(q, ox + s * (q.x - ox) + t)) use.push_back(&q);
    if (use.size() < 3) break;
    // Least squares for x' = o + s (x - o) + t with o the samples' mean x (decouples s, t).
    double mx = 0, mc = 0;
    for (const Sample* q : use) {
      mx += q->x;
      mc += q->target;
    }
    mx /= double(use.size());
    mc /= double(use.size());
    double sxx = 0, sxc = 0;
    for (const Sample* q : use) {
      sxx += (q->x - mx) * (q->x - mx);
      sxc += (q->x - mx) * (q->target - mc);
    }
    // A scale needs samples spread sideways (sleeves or legs), not only the spine.
    const bool spread = fit_scale && sxx > double(use.size()) * 0.05 * 0.05;
    const double ns = spread ? std::clamp(sxc / sxx, 0.85, 1.2) : 1.0;
    const double nt = std::clamp(mc - mx, -0.05, 0.05);
    const bool converged = std::abs(ns - s) * height < 5e-4 && std::abs(nt - t) < 5e-4;
    s = ns;
    t = nt;
    ox = mx;
    if (converged) break;
  }
  // A garment made on this body keeps the body's skeleton: the fit is used only when the body's
  // joints are clearly off-centre (> 2 cm rms), it halves that, and no joint leaves G.
  int inside_fit = 0;
  const double rms_fit = rms(samples_at(s, t, ox, &inside_fit), s, t, ox);
  const bool worth_it =
      rms_identity > 0.02 && rms_fit < 0.5 * rms_identity && inside_fit >= inside_identity;
  if (!worth_it) {
    s = 1;
    t = 0;
    ox = 0;
  }

  Skeleton guess = body_skeleton;
  for (int b = 0; b < guess.size(); ++b) {
    guess.head.row(b) = place(body_skeleton.head.row(b).transpose(), s, t, ox).transpose();
    guess.tail.row(b) = place(body_skeleton.tail.row(b).transpose(), s, t, ox).transpose();
  }
  return embed_skeleton(garment_bvh, guess, body_skeleton, front, options);
}

}  // namespace gf
