// The adjustment's tests of G against the body (§5.3, both cases) and against itself, and the
// penetration constraints they give, over the one AdjustState of a call (adjust_state.h).
#include <algorithm>
#include <cmath>
#include <memory>
#include <unordered_map>

#include "adjust_state.h"

namespace gf {

namespace {

constexpr double kMaxPenetrationWeight = 1e5;
// A penetration that persists after a solve is pulled this much harder on the next.
constexpr double kGrowth = 4.0;
// Body vertices up to this much beyond the cover distance of G are watched (G moves).
constexpr double kCandidateMargin = 0.03;
constexpr double kSlackMargin = 0.0005;
// A penetrating patch moves out by its deepest part within this distance (§5.3, keeping folds).
constexpr double kPatchRadius = 0.03;
// A vertex deeper than this whose way out to the closest body point turns more than 45 degrees
// from G's outward normal goes out along that normal instead, when the body ends within
// kNormalExitReach of the closest depth (twice it, plus 2 cm).
constexpr double kNormalExitDepth = 0.01;
constexpr double kNormalExitCos = 0.7071;
constexpr double kNormalExitReach = 0.02;
// First lambda of a constraint that moves a layer of G off another, against the detail term:
// a crossing is local, and a local bump costs that term much more than the body's fixes do.
constexpr double kApartWeight = 0.1;

// The largest step of G near a point, for skipping body vertices whose test G's move cannot
// have changed: each garment vertex's step is binned in the cells of its old and new position,
// and a point reads the 27 cells around its own. A cell is as wide as the reach of a body
// vertex's test plus an edge of G, so every garment point that can change the test is seen.
class MovementGrid {
 public:
  MovementGrid(const MatX3& before, const MatX3& after, double cell) : cell_(cell) {
    std::unordered_map<long long, std::pair<Eigen::Vector3i, double>> own;
    for (int i = 0; i < before.rows(); ++i) {
      const double step = (after.row(i) - before.row(i)).norm();
      if (!(step > 0)) continue;
      for (const Vec3 p : {Vec3(before.row(i).transpose()), Vec3(after.row(i).transpose())}) {
        const Eigen::Vector3i c(cell_of(p, 0), cell_of(p, 1), cell_of(p, 2));
        auto& m = own.try_emplace(key(c[0], c[1], c[2]), c, 0.0).first->second.second;
        m = std::max(m, step);
      }
    }
    // Each cell's largest step spread over the 27 cells around it, so that near() reads one
    // cell (it runs for every candidate body vertex, every pass).
    for (const auto& entry : own) {
      const auto& [c, step] = entry.second;
      for (int dx = -1; dx <= 1; ++dx)
        for (int dy = -1; dy <= 1; ++dy)
          for (int dz = -1; dz <= 1; ++dz) {
            double& m = max_[key(c[0] + dx, c[1] + dy, c[2] + dz)];
            m = std::max(m, step);
          }
    }
  }
  double near(const Vec3& p) const {
    const auto it = max_.find(key(cell_of(p, 0), cell_of(p, 1), cell_of(p, 2)));
    return it != max_.end() ? it->second : 0.0;
  }

 private:
  int cell_of(const Vec3& p, int axis) const { return int(std::floor(p[axis] / cell_)); }
  static long long key(int x, int y, int z) {
    return ((long long)(x & 0x1fffff) << 42) | ((long long)(y & 0x1fffff) << 21) | (z & 0x1fffff);
  }
  double cell_;
  std::unordered_map<long long, double> max_;
};

}  // namespace

double LocalAdjuster::candidate_reach(const AdjustOptions& options) {
  return options.cover_distance_m + kCandidateMargin;
}

// §5.3 pushes a vertex inside the body to its closest body point. Where the body is much
// bigger than the garment's (a large bust under a shirt cut for a small one) that point is
// off to the side: the cloth would part around the bump and let it through. Cloth pushed
// out moves along its normal, so a deep vertex whose closest way out turns away from G's
// outward normal leaves along that normal, through the first exit there. The normals are
// those of matching (§5.2, smoothed, turned outward): a button or a ruffle moves as the
// cloth under it does, not along its own small faces.
// Where G's own faces turn away from that normal (the rim of a button, a strap's edge) the
// closest way out stays.
void LocalAdjuster::aim_along_garment(const AdjustCall& call, AdjustState& s, const MatX3& X) const {
  const int nf = int(F_.rows());
  if (s.outward.rows() != n_) return;
  bool deep = false;
  for (const auto& hit : s.found.inside) deep = deep || hit.depth > kNormalExitDepth;
  if (!deep) return;
  MatX3 vertex_out;
  vertex_out.setZero(n_, 3);
  for (int f = 0; f < nf; ++f) {
    const Vec3 a = X.row(F_(f, 0)), b = X.row(F_(f, 1)), c = X.row(F_(f, 2));
    const Vec3 n2 = s.side[size_t(f)] * (b - a).cross(c - a);
    for (int k = 0; k < 3; ++k) vertex_out.row(F_(f, k)) += n2.transpose();
  }
  for (auto& hit : s.found.inside) {
    // Where two parts of the body overlap (an arm pressed into the torso) the cloth between
    // them goes out between them, the closest way: along its normal it would cross the arm.
    if (hit.depth <= kNormalExitDepth || hit.overlap) continue;
    const int v = hit.vertex;
    const Vec3 ng = s.outward.row(v).transpose();
    const Vec3 x = X.row(v).transpose();
    const Vec3 way = hit.surface - x;
    if (!(ng.norm() > 0.5) || way.dot(ng) > kNormalExitCos * way.norm()) continue;
    const Vec3 own = vertex_out.row(v).transpose();
    if (!(own.dot(ng) > kNormalExitCos * own.norm())) continue;
    // The first crossing only, through a surface facing that way, into the open: not
    // through an arm pressed against the torso to its far side.
    const RayHit h = call.body_bvh().raycast(x, ng, 2 * hit.depth + kNormalExitReach);
    if (h.triangle < 0) continue;
    const Vec3 nh = interpolated_normal(call.body.F, call.body_normals, h.triangle, h.bary);
    const Vec3 beyond = x + (h.t + call.options.offset_m) * ng;
    if (!(nh.dot(ng) > kNormalExitCos) || call.body_inside.signed_distance(beyond) <= 0) continue;
    hit.surface = beyond;   // depth stays the closest one: it sets the patch's shift
    hit.normal = ng;
    ++call.report.normal_exits;
  }
}

// Garment vertices inside the body (§5.3, first case). Signed distance is 1-Lipschitz, so a
// vertex found outside by s stays outside until it has moved by s: only the others are
// queried again. `first`: the start, whose closest body points are kept.
void LocalAdjuster::detect_inside(const AdjustCall& call, AdjustState& s, const MatX3& X, bool first) const {
  s.found.inside.clear();
  s.found.inside_count = 0;
  const double margin = call.margin;
  for (int i = 0; i < n_; ++i) {
    if (!first && s.last_sd[i] - margin > (X.row(i) - s.last_x.row(i)).norm()) continue;
    ClosestPoint cp;
    const double sd = call.body_inside.signed_distance(X.row(i), &cp);
    s.last_sd[i] = sd;
    s.last_x.row(i) = X.row(i);
    if (first) s.start_closest[i] = cp;
    if (sd < margin && cp.triangle >= 0) {
      // Inside under a sheet another part buries (a seated thigh in the belly): out through
      // the nearest exposed surface, not onto the buried sheet (still inside the body).
      const ClosestPoint out = sd < 0 ? call.body_inside.way_out(X.row(i).transpose(), cp) : cp;
      const double depth = sd < 0 ? out.distance : -sd;
      // Out along the way to the exit point: in a crease where an arm overlaps the torso the
      // vertex normals there average both sides and would point back into the body.
      Vec3 nh = interpolated_normal(call.body.F, call.body_normals, out.triangle, out.bary);
      const Vec3 exit = out.point - X.row(i).transpose();
      if (sd < 0 && exit.norm() > 1e-6 && exit.dot(nh) > 0) nh = exit.normalized();
      const bool overlap = out.triangle != cp.triangle;
      s.found.inside.push_back({i, depth, out.point + call.options.offset_m * nh, nh, overlap});
      s.found.inside_count += sd < 0;
    }
  }
  aim_along_garment(call, s, X);
}

// Covered body vertices outside G (§5.3, second case), among the candidates: body vertices
// near G at the start. One that was found well inside G (or far from it) is tested again only
// once G has moved enough near it (since s.detected_at, with `moved`) to change that; `exact`
// tests them all. `refit`: X is new to the garment BVH.
void LocalAdjuster::detect_outside(const AdjustCall& call, AdjustState& s, const MatX3& X, bool refit,
                                   bool moved, bool exact) const {
  const AdjustOptions& options = call.options;
  const double margin = call.margin;
  const int nf = int(F_.rows());
  s.found.outside.clear();
  s.found.outside_count = 0;
  std::unique_ptr<MovementGrid> grid;
  if (moved) grid = std::make_unique<MovementGrid>(s.detected_at, X, call.cell);
  if (refit) s.garment_bvh.refit(X);
  for (int f = 0; f < nf; ++f) {
    const Vec3 a = X.row(F_(f, 0)), b = X.row(F_(f, 1)), c = X.row(F_(f, 2));
    const Vec3 n2 = (b - a).cross(c - a);
    const double len = n2.norm();
    s.face_normal.row(f) = (len > 0 ? Vec3(s.side[f] * n2 / len) : Vec3::Zero()).transpose();
  }
  size_t kept = 0;
  for (int bv : s.candidates) {
    const Vec3 q = call.body.V.row(bv);
    if (grid) s.slack[bv] -= grid->near(q);
    if (!exact && s.slack[bv] > 0) {
      s.candidates[kept++] = bv;
      continue;
    }
    const ClosestPoint cp = s.garment_bvh.closest(q, options.cover_distance_m + kCandidateMargin);
    s.candidates[kept++] = bv;
    if (cp.triangle < 0) {   // out of reach until G moves by the margin
      s.slack[bv] = kCandidateMargin;
      continue;
    }
    const int f = cp.triangle;
    s.slack[bv] = 0.5 * (cp.distance - options.cover_distance_m);
    if (cp.distance > options.cover_distance_m) continue;
    if (boundary_[F_(f, 0)] || boundary_[F_(f, 1)] || boundary_[F_(f, 2)]) continue;
    const Vec3 nout = s.face_normal.row(f);
    const Vec3 nbv = call.body_normals.row(bv);
    // Outside G along its outward normal, in front of the face rather than beside its edge
    // (not a finger beyond a cuff), where the body faces the same way (not a torso vertex
    // next to the inner side of a sleeve), and not by more than a garment cuts into a body
    // (a hand beyond a cuff, a neck above a collar).
    const double out = (q - cp.point).dot(nout);
    s.slack[bv] = std::max(s.slack[bv], -0.5 * (out + margin) - kSlackMargin);
    if (out > -margin && out <= options.cover_depth_m && std::abs(out) >= 0.5 * cp.distance &&
        nbv.dot(nout) > 0.5) {
      s.found.outside.push_back({bv, f, cp.bary, q + options.offset_m * nbv, out > 0});
      s.found.outside_count += out > 0;
    }
  }
  s.candidates.resize(kept);
}

// G through itself (not as given): the layer that was outside at rest moves out over the
// other (self_crossing.h). Uses the garment BVH and face normals as detect_outside left them;
// only pairs with a triangle that moved since the last test are tested again.
void LocalAdjuster::detect_crossings(const AdjustCall& call, AdjustState& s) const {
  s.found.crossing.clear();
  s.found.crossing_count = 0;
  if (!call.options.resolve_self_crossings) return;
  update_self_crossings(s.garment_bvh, s.crossings, s.crossings_at);
  s.found.crossing = apart_moves(s.crossings, s.crossings_at, rest_V_, F_, s.side, s.face_normal,
                                 designed_crossing_, call.body_inside, call.options.offset_m,
                                 &s.found.crossing_count);
}

// For each hit: (deepest depth among hits of its patch within kPatchRadius) - own depth.
std::vector<double> LocalAdjuster::patch_shift(AdjustState& s, const std::vector<InsideHit>& hits,
                                               const MatX3& X) const {
  std::vector<int>& hit_of = s.hit_of;
  std::vector<int>& seen = s.seen;
  std::vector<int>& queue = s.queue;
  for (size_t h = 0; h < hits.size(); ++h) hit_of[hits[h].vertex] = int(h);
  std::vector<double> out(hits.size(), 0.0);
  for (size_t h = 0; h < hits.size(); ++h) {
    const int v0 = hits[h].vertex;
    double deepest = hits[h].depth;
    queue.assign(1, v0);
    seen[v0] = int(h);
    for (size_t q = 0; q < queue.size(); ++q) {
      const int v = queue[q];
      deepest = std::max(deepest, hits[hit_of[v]].depth);
      for (int a = adjacency_start_[v]; a < adjacency_start_[v + 1]; ++a) {
        const int w = adjacency_[a];
        if (hit_of[w] < 0 || seen[w] == int(h) ||
            (X.row(w) - X.row(v0)).squaredNorm() > kPatchRadius * kPatchRadius)
          continue;
        seen[w] = int(h);
        queue.push_back(w);
      }
    }
    out[h] = deepest - hits[h].depth;
  }
  for (const auto& hit : hits) hit_of[hit.vertex] = -1, seen[hit.vertex] = -1;
  for (int v : queue) seen[v] = -1;
  return out;
}

// §5.3: new penetrations get a constraint; ones that persist are pulled harder. Earlier
// constraints stay, so that what was fixed stays fixed (no oscillation).
//
// A penetrating patch of G moves out as a whole, by the depth of its deepest part nearby:
// each vertex goes to its closest body point plus that difference, so that folds and
// ruffles cutting into the body keep their shape instead of being flattened onto it.
void LocalAdjuster::add_penetration_constraints(const AdjustCall& call, AdjustState& s, const MatX3& X) const {
  const AdjustOptions& options = call.options;
  const std::vector<InsideHit>& inside = s.found.inside;
  VecX& vertex_shift = s.vertex_shift;
  const std::vector<double> shift = patch_shift(s, inside, X);
  for (size_t h = 0; h < inside.size(); ++h) vertex_shift[inside[h].vertex] = shift[h];
  for (size_t h = 0; h < inside.size(); ++h) {
    const InsideHit& hit = inside[h];
    const Vec3 target = hit.surface + shift[h] * hit.normal;
    int& k = s.pen_of[hit.vertex];
    if (k < 0) {
      k = int(s.pen.size());
      s.pen.push_back({Eigen::Vector3i(hit.vertex, -1, -1), Vec3(1, 0, 0), target,
                       options.penetration_weight});
    } else {
      s.pen[k].target = target;
      if (hit.depth > 0) s.pen[k].lambda = std::min(kGrowth * s.pen[k].lambda, kMaxPenetrationWeight);
    }
  }
  for (const auto& h : s.found.outside) {
    int& k = s.cover_of[h.body_vertex];
    // Where that point of G belongs to a patch moving out, it moves out with it.
    double patch = 0;
    for (int j = 0; j < 3; ++j) patch += h.bary[j] * vertex_shift[F_(h.triangle, j)];
    const SurfaceConstraint c{
        Eigen::Vector3i(F_(h.triangle, 0), F_(h.triangle, 1), F_(h.triangle, 2)), h.bary,
        h.target + patch * Vec3(call.body_normals.row(h.body_vertex).transpose()),
        options.penetration_weight};
    if (k < 0) {
      k = int(s.cover.size());
      s.cover.push_back(c);
    } else {
      const double lambda = h.penetrating ? std::min(kGrowth * s.cover[k].lambda, kMaxPenetrationWeight)
                                          : s.cover[k].lambda;
      s.cover[k] = c;
      s.cover[k].lambda = lambda;
    }
  }
  for (const auto& hit : inside) vertex_shift[hit.vertex] = 0;
  for (const auto& h : s.found.crossing) {
    const auto [found, fresh] = s.apart_of.try_emplace(h.key, int(s.apart.size()));
    if (fresh) {
      s.apart.push_back({h.vertex, h.weight, h.target, kApartWeight * options.laplacian_weight});
    } else {
      SurfaceConstraint& c = s.apart[size_t(found->second)];
      c = {h.vertex, h.weight, h.target, std::min(kGrowth * c.lambda, kMaxPenetrationWeight)};
    }
  }
  add_edge_constraints(call, s);
}

}  // namespace gf
