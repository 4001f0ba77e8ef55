#include "local_adjust.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <unordered_map>

#include "metrics.h"
#include "self_crossing.h"

namespace gf {

namespace {

// Least anchor: keeps the normal equations positive definite on pieces of G that carry no
// constraint (they then stay where they are).
constexpr double kRegularization = 1e-9;
constexpr double kMaxPenetrationWeight = 1e5;
// A penetration that persists after a solve is pulled this much harder on the next.
constexpr double kGrowth = 4.0;
// Changed constraints up to which a pass solves with the factors it has (rank-one terms; new
// ones: AdjustOptions::max_new_update_terms): all of them make a dense system of their count.
constexpr size_t kMaxUpdateTerms = 256;
// ... and what is kept for them across passes and edits (their dense system grows as its square).
constexpr int kMaxKeptTerms = 1024;
// Smoothed copy for the matching normals (§5.2): 5 implicit steps of 2 squared edge lengths.
constexpr int kSmoothingIterations = 5;
constexpr double kSmoothingStep = 2.0;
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
// A crossing of G through itself is undone by the layer that was outside at rest moving out,
// when the edge lay on one side of the triangle at rest within this distance of it (nested
// layers: a turned-in cuff in its sleeve, a lining in its shell).
constexpr double kNestedReach = 0.05;
constexpr int kDesignedCrossingRings = 2;
// Triangles that moved less than this since G's crossings were last found keep their crossings.
constexpr double kStill_m = 1e-6;
// Passes go on for crossings of G through itself while they get fewer, or for this many more.
constexpr int kCrossingPatience = 3;
// First lambda of a constraint that moves a layer of G off another, against the detail term:
// a crossing is local, and a local bump costs that term much more than the body's fixes do.
constexpr double kApartWeight = 0.1;

// Wall-clock laps into report fields (ms).
struct Timer {
  std::chrono::steady_clock::time_point t = std::chrono::steady_clock::now();
  void lap(double& into) {
    const auto now = std::chrono::steady_clock::now();
    into += std::chrono::duration<double, std::milli>(now - t).count();
    t = now;
  }
};

// 1 up to full, smoothly down to 0 at none.
double contact_fade(double d, double full, double none) {
  if (d <= full) return 1.0;
  if (d >= none) return 0.0;
  const double x = (none - d) / (none - full);
  return x * x * (3 - 2 * x);
}

int find_root(std::vector<int>& p, int x) {
  while (p[x] != x) x = p[x] = p[p[x]];
  return x;
}

// The largest step of G near a point, for skipping body vertices whose test G's move cannot
// have changed: each garment vertex's step is binned in the cells of its old and new position,
// and a point reads the 27 cells around its own. A cell is as wide as the reach of a body
// vertex's test plus an edge of G, so every garment point that can change the test is seen.
class MovementGrid {
 public:
  MovementGrid(const MatX3& before, const MatX3& after, double cell) : cell_(cell) {
    for (int i = 0; i < before.rows(); ++i) {
      const double step = (after.row(i) - before.row(i)).norm();
      if (!(step > 0)) continue;
      for (const Vec3 p : {Vec3(before.row(i).transpose()), Vec3(after.row(i).transpose())}) {
        double& m = max_[key(cell_of(p, 0), cell_of(p, 1), cell_of(p, 2))];
        m = std::max(m, step);
      }
    }
  }
  double near(const Vec3& p) const {
    double m = 0;
    const int x = cell_of(p, 0), y = cell_of(p, 1), z = cell_of(p, 2);
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const auto it = max_.find(key(x + dx, y + dy, z + dz));
          if (it != max_.end()) m = std::max(m, it->second);
        }
    return m;
  }

 private:
  int cell_of(const Vec3& p, int axis) const { return int(std::floor(p[axis] / cell_)); }
  static long long key(int x, int y, int z) {
    return ((long long)(x & 0x1fffff) << 42) | ((long long)(y & 0x1fffff) << 21) | (z & 0x1fffff);
  }
  double cell_;
  std::unordered_map<long long, double> max_;
};

// A garment vertex inside the body, and where §5.3 puts it: its closest body point, pushed
// out along the body normal.
struct InsideHit {
  int vertex;
  double depth;       // -signed distance (negative for a near miss outside)
  Vec3 surface;       // closest body point, pushed out by the offset
  Vec3 normal;        // body normal there
  bool overlap;       // the closest body point lies inside another part (see InsideTest::way_out)
};

// A covered body vertex outside G (§5.3, second case): the point of G closest to it (Eq. 1,
// barycentric in a garment triangle) is to move onto it, pushed out along its normal.
struct CoverHit {
  int body_vertex;
  int triangle;
  Vec3 bary;
  Vec3 target;
  bool penetrating;
};

// A point of G on the wrong side of another layer of G (an edge crossing a triangle), and
// where it goes. key: the vertex, or nv + triangle * nv + vertex for a point of a triangle.
struct CrossingHit {
  long long key;
  Eigen::Vector3i vertex;
  Vec3 weight;
  Vec3 target;
};

// The constraints' lambda summed per w (their part of the system), sorted by w.
std::vector<RankOneTerm> constraint_weights(const std::vector<SurfaceConstraint>& fixed,
                                           const std::vector<SurfaceConstraint>& pen,
                                           const std::vector<SurfaceConstraint>& cover,
                                           const std::vector<SurfaceConstraint>& apart) {
  std::vector<RankOneTerm> w;
  w.reserve(fixed.size() + pen.size() + cover.size() + apart.size());
  for (const auto* list : {&fixed, &pen, &cover, &apart})
    for (const auto& c : *list)
      if (c.lambda != 0) w.push_back({c.vertex, c.weight, c.lambda});
  std::sort(w.begin(), w.end(), w_less);
  size_t out = 0;
  for (size_t i = 0; i < w.size(); ++i) {
    if (out > 0 && same_w(w[out - 1], w[i])) w[out - 1].delta += w[i].delta;
    else w[out++] = w[i];
  }
  w.resize(out);
  return w;
}

// now - before, per w (both sorted by w); equal weights give no term.
std::vector<RankOneTerm> weight_changes(const std::vector<RankOneTerm>& before,
                                       const std::vector<RankOneTerm>& now) {
  std::vector<RankOneTerm> terms;
  size_t i = 0, j = 0;
  while (i < before.size() || j < now.size()) {
    if (j == now.size() || (i < before.size() && w_less(before[i], now[j]))) {
      terms.push_back(before[i++]);
      terms.back().delta = -terms.back().delta;
    } else if (i == before.size() || w_less(now[j], before[i])) {
      terms.push_back(now[j++]);
    } else {
      if (now[j].delta != before[i].delta)
        terms.push_back({now[j].vertex, now[j].weight, now[j].delta - before[i].delta});
      ++i, ++j;
    }
  }
  return terms;
}

}  // namespace

// What one adjust() leaves for the next from the same start on the same body (an edit of the
// loading regions or of girth targets): all that depends on the start and the body alone, as
// it stood before the first solve, and the penetration constraints that made the result
// penetration-free, which the next call starts with.
struct LocalAdjuster::WarmStart {
  MatX3 start;
  const double* body_data = nullptr;
  Eigen::Index body_rows = 0;
  double search_radius_m = 0, cover_distance_m = 0, cover_depth_m = 0, offset_m = 0;
  bool resolve_self_crossings = true;
  std::vector<ClosestPoint> start_closest;
  std::vector<InsideHit> inside;
  int inside_count = 0;
  std::vector<double> side;
  MatX3 outward;
  MatchingPairs pairs;
  TriangleBvh garment_bvh;
  std::vector<CoverHit> outside;
  int outside_count = 0;
  std::vector<CrossingHit> crossing;
  std::vector<SurfaceConstraint> pen, cover, apart;
  std::vector<int> pen_of, cover_of;
  std::unordered_map<long long, int> apart_of;
  std::vector<EdgeCrossing> end_crossings;
  MatX3 end_crossings_at;
  // The tests' state at the end of the call: an edit's solve moves G from there, only near the
  // edit, so most body vertices' slack still holds and the next call skips them.
  MatX3 end_x, end_last_x;
  VecX end_sd;
  std::vector<int> end_candidates;
  std::vector<double> end_slack;

  bool matches(const MatX3& s, const TriMesh& body, const AdjustOptions& o) const {
    return body_data == body.V.data() && body_rows == body.V.rows() &&
           search_radius_m == o.search_radius_m && cover_distance_m == o.cover_distance_m &&
           cover_depth_m == o.cover_depth_m && offset_m == o.offset_m &&
           resolve_self_crossings == o.resolve_self_crossings && start.rows() == s.rows() &&
           start == s;
  }
};

LocalAdjuster::LocalAdjuster() = default;
LocalAdjuster::~LocalAdjuster() = default;

void LocalAdjuster::precompute(const TriMesh& rest) {
  const int n = int(rest.V.rows());
  if (n == 0 || rest.F.rows() == 0)
    throw Error(Status::invalid_argument, "local adjustment needs a garment with triangles");
  if (rest.F.minCoeff() < 0 || rest.F.maxCoeff() >= n)
    throw Error(Status::invalid_argument, "garment face indices are out of range");
  if (!rest.V.allFinite())
    throw Error(Status::invalid_argument, "garment positions are not finite");
  n_ = n;
  F_ = rest.F;
  rest_V_ = rest.V;
  ready_ = false;
  warm_.reset();

  // Eq. 3 with cotangent weights, each row normalised (L = I - W, sum_j w_ij = 1), so that
  // Laplacian coordinates are lengths and constraint weights lambda ~ 1 balance them.
  const SparseMat C = cotangent_matrix(rest.V, rest.F);
  std::vector<Eigen::Triplet<double>> trip;
  trip.reserve(C.nonZeros() + 9 * size_t(rest.F.rows()));
  VecX diag = VecX::Zero(n);
  for (int k = 0; k < C.outerSize(); ++k)
    for (SparseMat::InnerIterator it(C, k); it; ++it)
      if (it.row() != it.col()) diag[it.row()] += it.value();
  for (int k = 0; k < C.outerSize(); ++k)
    for (SparseMat::InnerIterator it(C, k); it; ++it)
      if (it.row() != it.col() && diag[it.row()] > 0)
        trip.emplace_back(it.row(), it.col(), -it.value() / diag[it.row()]);
  for (int i = 0; i < n; ++i)
    if (diag[i] > 0) trip.emplace_back(i, i, 1.0);
  L_.resize(n, n);
  L_.setFromTriplets(trip.begin(), trip.end());

  // Pattern of every pair of vertices sharing a face (explicit zeros): constraint terms on a
  // vertex, an edge or a triangle of G then never add entries, and the symbolic factorization
  // of the normal equations is done once, here.
  trip.clear();
  for (int f = 0; f < rest.F.rows(); ++f)
    for (int a = 0; a < 3; ++a)
      for (int b = 0; b < 3; ++b) trip.emplace_back(rest.F(f, a), rest.F(f, b), 0.0);
  SparseMat pattern(n, n);
  pattern.setFromTriplets(trip.begin(), trip.end());
  K0_ = SparseMat(L_.transpose() * L_) + pattern;
  K0_.makeCompressed();
  K_ = K0_;
  diagonal_.resize(n);
  for (int i = 0; i < n; ++i) diagonal_[i] = entry(i, i);
  factored_ = Factored{};
  updated_solver_.reset();
  solver_.analyzePattern(K_);
  if (solver_.info() != Eigen::Success)
    throw Error(Status::solver_failed, "could not analyse the local adjustment system");
  flow_ = CurvatureFlow(rest, kSmoothingStep);

  // Vertex adjacency (CSR).
  {
    const auto edges = mesh_edges(rest.F);
    adjacency_start_.assign(n + 1, 0);
    for (const auto& e : edges) ++adjacency_start_[e[0] + 1], ++adjacency_start_[e[1] + 1];
    for (int i = 0; i < n; ++i) adjacency_start_[i + 1] += adjacency_start_[i];
    adjacency_.resize(adjacency_start_[n]);
    std::vector<int> fill(adjacency_start_.begin(), adjacency_start_.end() - 1);
    for (const auto& e : edges) adjacency_[fill[e[0]]++] = e[1], adjacency_[fill[e[1]]++] = e[0];
  }

  // Open boundary vertices (an edge used by one face only), and patches of faces joined by
  // edges that both faces traverse in opposite directions (consistently oriented).
  boundary_.assign(n, 0);
  const int nf = int(rest.F.rows());
  std::vector<int> root(nf);
  for (int f = 0; f < nf; ++f) root[f] = f;
  {
    struct Half {
      int lo, hi, face;
      bool forward;
    };
    std::vector<Half> half;
    half.reserve(3 * size_t(nf));
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) {
        const int i = rest.F(f, k), j = rest.F(f, (k + 1) % 3);
        half.push_back({std::min(i, j), std::max(i, j), f, i < j});
      }
    std::sort(half.begin(), half.end(), [](const Half& a, const Half& b) {
      return a.lo != b.lo ? a.lo < b.lo : a.hi < b.hi;
    });
    for (size_t s = 0; s < half.size();) {
      size_t e = s;
      while (e < half.size() && half[e].lo == half[s].lo && half[e].hi == half[s].hi) ++e;
      if (e - s == 1) boundary_[half[s].lo] = boundary_[half[s].hi] = 1;
      if (e - s == 2 && half[s].forward != half[s + 1].forward) {
        const int a = find_root(root, half[s].face), b = find_root(root, half[s + 1].face);
        if (a != b) root[a] = b;
      }
      s = e;
    }
  }
  patch_.assign(nf, -1);
  std::vector<int> id(nf, -1);
  patches_ = 0;
  for (int f = 0; f < nf; ++f) {
    const int r = find_root(root, f);
    if (id[r] < 0) id[r] = patches_++;
    patch_[f] = id[r];
  }
  // Crossings G has as given (layers of an outfit modelled through each other) stay: only those
  // the fit makes are undone.
  // The intersection curve of two such layers slides over both as they move, so their
  // neighbourhood (two rings around the crossing edges and triangles) is left alone too.
  designed_crossing_.assign(n, 0);
  for (const EdgeCrossing& c : self_crossings(TriangleBvh(rest))) {
    designed_crossing_[c.a] = designed_crossing_[c.b] = 1;
    for (int k = 0; k < 3; ++k) designed_crossing_[rest.F(c.triangle, k)] = 1;
  }
  for (int ring = 0; ring < kDesignedCrossingRings; ++ring) {
    std::vector<char> grown = designed_crossing_;
    for (int v = 0; v < n; ++v)
      if (designed_crossing_[v])
        for (int a = adjacency_start_[v]; a < adjacency_start_[v + 1]; ++a) grown[adjacency_[a]] = 1;
    designed_crossing_.swap(grown);
  }
  ready_ = true;
}

int LocalAdjuster::entry(int row, int col) const {
  const int at = sparse_entry(K_, row, col);
  if (at < 0)
    throw Error(Status::invalid_argument,
                "a surface constraint's vertices must belong to one face of the garment");
  return at;
}

void LocalAdjuster::add_constraint_terms(const SurfaceConstraint& c) {
  double* value = K_.valuePtr();
  for (int a = 0; a < 3; ++a) {
    if (c.vertex[a] < 0) continue;
    for (int b = 0; b < 3; ++b) {
      if (c.vertex[b] < 0) continue;
      value[entry(c.vertex[a], c.vertex[b])] += c.lambda * c.weight[a] * c.weight[b];
    }
  }
}

MatX3 LocalAdjuster::adjust(const MatX3& start, const TriMesh& body, const InsideTest& body_inside,
                            const MatX3& body_normals, const VecX& region_t,
                            const AdjustOptions& options,
                            const std::vector<SurfaceConstraint>& extra, AdjustReport* report) {
  if (!ready_) throw Error(Status::not_ready, "local adjustment was run before precompute");
  if (start.rows() != n_)
    throw Error(Status::invalid_argument, "the garment to adjust has a different vertex count");
  if (!start.allFinite())
    throw Error(Status::invalid_argument, "the garment to adjust has non-finite positions");
  const int nb = int(body.V.rows());
  if (nb == 0 || body.F.rows() == 0 || body_inside.bvh().empty())
    throw Error(Status::invalid_argument, "local adjustment needs a body with triangles");
  if (body_normals.rows() != nb)
    throw Error(Status::invalid_argument, "local adjustment needs one normal per body vertex");
  if (region_t.size() != 0 && region_t.size() != nb)
    throw Error(Status::invalid_argument,
                "the loading coefficients must have one value per body vertex");
  if (!(options.offset_m >= 0) || !(options.search_radius_m >= 0) ||
      !(options.cover_distance_m >= 0) || !(options.penetration_weight > 0) ||
      !(options.anchor_weight >= 0) || !(options.laplacian_weight > 0) ||
      !(options.loading_weight >= 0) || !(options.contact_full_m >= 0) ||
      !(options.contact_none_m >= options.contact_full_m))
    throw Error(Status::invalid_argument, "local adjustment options must not be negative");
  for (const auto& c : extra)
    for (int k = 0; k < 3; ++k)
      if (c.vertex[k] >= n_ || c.vertex[k] < -1 || !c.target.allFinite() || !(c.lambda >= 0))
        throw Error(Status::invalid_argument, "a surface constraint is out of range or not finite");
  AdjustReport local_report;
  AdjustReport& rep = report ? *report : local_report;
  rep = AdjustReport{};
  Timer timer;

  const TriangleBvh& body_bvh = body_inside.bvh();
  const int max_iterations = std::clamp(options.max_iterations, 1, 100);
  const int nf = int(F_.rows());

  // Garment vertices inside the body (§5.3, first case). Signed distance is 1-Lipschitz, so a
  // vertex found outside by s stays outside until it has moved by s: only the others are
  // queried again.
  VecX last_sd = VecX::Constant(n_, -1.0);
  MatX3 last_x = start;
  std::vector<ClosestPoint> start_closest(n_);
  std::vector<InsideHit> inside;
  // Near misses (within half the offset) are constrained too, so that neighbours pulled
  // along do not sink in on the next solve.
  const double margin = 0.5 * options.offset_m;
  int inside_count = 0, outside_count = 0;
  // §5.3 pushes a vertex inside the body to its closest body point. Where the body is much
  // bigger than the garment's (a large bust under a shirt cut for a small one) that point is
  // off to the side: the cloth would part around the bump and let it through. Cloth pushed
  // out moves along its normal, so a deep vertex whose closest way out turns away from G's
  // outward normal leaves along that normal, through the first exit there. The normals are
  // those of matching (§5.2, smoothed, turned outward): a button or a ruffle moves as the
  // cloth under it does, not along its own small faces.
  // Where G's own faces turn away from that normal (the rim of a button, a strap's edge) the
  // closest way out stays.
  MatX3 outward;   // set below, with the matching pairs
  std::vector<double> side;   // outward side of G's faces (+1: along the face normal)
  MatX3 vertex_out;
  auto aim_along_garment = [&](const MatX3& X) {
    if (outward.rows() != n_) return;
    bool deep = false;
    for (const auto& hit : inside) deep = deep || hit.depth > kNormalExitDepth;
    if (!deep) return;
    vertex_out.setZero(n_, 3);
    for (int f = 0; f < nf; ++f) {
      const Vec3 a = X.row(F_(f, 0)), b = X.row(F_(f, 1)), c = X.row(F_(f, 2));
      const Vec3 n2 = side[size_t(f)] * (b - a).cross(c - a);
      for (int k = 0; k < 3; ++k) vertex_out.row(F_(f, k)) += n2.transpose();
    }
    for (auto& hit : inside) {
      // Where two parts of the body overlap (an arm pressed into the torso) the cloth between
      // them goes out between them, the closest way: along its normal it would cross the arm.
      if (hit.depth <= kNormalExitDepth || hit.overlap) continue;
      const int v = hit.vertex;
      const Vec3 ng = outward.row(v).transpose();
      const Vec3 x = X.row(v).transpose();
      const Vec3 way = hit.surface - x;
      if (!(ng.norm() > 0.5) || way.dot(ng) > kNormalExitCos * way.norm()) continue;
      const Vec3 own = vertex_out.row(v).transpose();
      if (!(own.dot(ng) > kNormalExitCos * own.norm())) continue;
      // The first crossing only, through a surface facing that way, into the open: not
      // through an arm pressed against the torso to its far side.
      const RayHit h = body_bvh.raycast(x, ng, 2 * hit.depth + kNormalExitReach);
      if (h.triangle < 0) continue;
      const Vec3 nh = interpolated_normal(body.F, body_normals, h.triangle, h.bary);
      const Vec3 beyond = x + (h.t + options.offset_m) * ng;
      if (!(nh.dot(ng) > kNormalExitCos) || body_inside.signed_distance(beyond) <= 0) continue;
      hit.surface = beyond;   // depth stays the closest one: it sets the patch's shift
      hit.normal = ng;
      ++rep.normal_exits;
    }
  };
  auto detect_inside = [&](const MatX3& X, bool first) {
    inside.clear();
    inside_count = 0;
    for (int i = 0; i < n_; ++i) {
      if (!first && last_sd[i] - margin > (X.row(i) - last_x.row(i)).norm()) continue;
      ClosestPoint cp;
      const double sd = body_inside.signed_distance(X.row(i), &cp);
      last_sd[i] = sd;
      last_x.row(i) = X.row(i);
      if (first) start_closest[i] = cp;
      if (sd < margin && cp.triangle >= 0) {
        // Inside under a sheet another part buries (a seated thigh in the belly): out through
        // the nearest exposed surface, not onto the buried sheet (still inside the body).
        const ClosestPoint out = sd < 0 ? body_inside.way_out(X.row(i).transpose(), cp) : cp;
        const double depth = sd < 0 ? out.distance : -sd;
        // Out along the way to the exit point: in a crease where an arm overlaps the torso the
        // vertex normals there average both sides and would point back into the body.
        Vec3 nh = interpolated_normal(body.F, body_normals, out.triangle, out.bary);
        const Vec3 exit = out.point - X.row(i).transpose();
        if (sd < 0 && exit.norm() > 1e-6 && exit.dot(nh) > 0) nh = exit.normalized();
        const bool overlap = out.triangle != cp.triangle;
        inside.push_back({i, depth, out.point + options.offset_m * nh, nh, overlap});
        inside_count += sd < 0;
      }
    }
    aim_along_garment(X);
  };
  // An edit of the loading regions or girths starts where the last call left off.
  const bool warm = warm_ && warm_->matches(start, body, options);
  rep.warm_start = warm;
  if (warm) {
    start_closest = warm_->start_closest;
    last_sd = warm_->end_sd;
    last_x = warm_->end_last_x;
    inside = warm_->inside;
    inside_count = warm_->inside_count;
  } else {
    detect_inside(start, true);
  }
  timer.lap(rep.ms_detect);

  // Outward side of G's faces: away from the body. Each consistently oriented patch by an
  // area-weighted vote of its faces against the body normal at their vertices' closest body
  // points; a face near the body that clearly disagrees with its patch (the upper layer of a
  // folded collar or lapel, which faces the body) follows the body instead.
  const TriMesh start_mesh{start, F_};
  MatchingPairs pairs;
  if (warm) {
    side = warm_->side;
    outward = warm_->outward;
    pairs = warm_->pairs;
    set_loading_weights(pairs, body, region_t);
  } else {
    MatX3 closest_normal = MatX3::Zero(n_, 3);
    for (int i = 0; i < n_; ++i)
      if (start_closest[i].triangle >= 0)
        closest_normal.row(i) = interpolated_normal(body.F, body_normals, start_closest[i].triangle,
                                                    start_closest[i].bary).transpose();
    std::vector<double> vote(patches_, 0.0), face_cos(nf, 0.0);
    std::vector<char> face_near(nf, 0);
    for (int f = 0; f < nf; ++f) {
      const Vec3 a = start.row(F_(f, 0)), b = start.row(F_(f, 1)), c = start.row(F_(f, 2));
      const Vec3 n2 = (b - a).cross(c - a);   // 2 area
      Vec3 nh = Vec3::Zero();
      double dmin = std::numeric_limits<double>::infinity();
      for (int k = 0; k < 3; ++k) {
        nh += closest_normal.row(F_(f, k)).transpose();
        dmin = std::min(dmin, start_closest[F_(f, k)].distance);
      }
      const double w = n2.dot(nh);
      vote[patch_[f]] += w;
      const double len = n2.norm() * nh.norm();
      face_cos[f] = len > 0 ? w / len : 0.0;
      face_near[f] = dmin < options.cover_distance_m;
    }
    side.resize(nf);
    for (int f = 0; f < nf; ++f) {
      side[f] = vote[patch_[f]] < 0 ? -1.0 : 1.0;
      if (face_near[f] && std::abs(face_cos[f]) > 0.5) side[f] = face_cos[f] < 0 ? -1.0 : 1.0;
    }

    // §5.2: matching pairs from the aligned garment, with normals of its smoothed copy (turned
    // outward); the pairs in loading regions pull G onto the body with the weights of Eq. 8.
    MatX3 normals = flow_.smoothed_normals(start, kSmoothingIterations);
    {
      VecX vertex_side = VecX::Zero(n_);
      for (int f = 0; f < nf; ++f)
        for (int k = 0; k < 3; ++k) vertex_side[F_(f, k)] += side[f];
      for (int i = 0; i < n_; ++i)
        if (vertex_side[i] < 0) normals.row(i) *= -1.0;
    }
    outward = normals;
    aim_along_garment(start);
    timer.lap(rep.ms_match);
    pairs = match_garment_to_body(start_mesh, normals, body, body_normals, body_bvh, region_t,
                                  options.search_radius_m);
  }

  // Extra constraints (girth targets, §5.4) come with the paper's lambda, relative to a unit
  // detail term.
  std::vector<SurfaceConstraint> fixed = extra;
  for (auto& c : fixed) c.lambda *= options.laplacian_weight;
  for (int i = 0; i < n_; ++i) {
    if (!(pairs.weight[i] > 0)) continue;
    // §5.1 asks loading regions to be in contact; a garment designed to stand off the body
    // there (a loose jacket) is left alone rather than shrunk onto it.
    const double gap = (pairs.point.row(i) - start.row(i)).norm();
    const double fade = contact_fade(gap, options.contact_full_m, options.contact_none_m);
    if (!(fade > 0)) continue;
    const Vec3 nh = interpolated_normal(body.F, body_normals, pairs.triangle[i], pairs.bary.row(i));
    // Onto the body along its normal at p_i: the pair sets how far the vertex is from the
    // body, not where it slides to (tangential pulls from neighbouring pairs stretch G).
    const Vec3 v = start.row(i).transpose();
    const Vec3 p = pairs.point.row(i).transpose() + options.offset_m * nh;
    fixed.push_back({Eigen::Vector3i(i, -1, -1), Vec3(1, 0, 0), Vec3(v + (p - v).dot(nh) * nh),
                     options.loading_weight * fade * pairs.weight[i]});
    ++rep.loading_constraints;
  }
  timer.lap(rep.ms_match);

  // Covered body vertices outside G (§5.3, second case). Candidates: body vertices near G at
  // the start; one that was found well inside G (or far from it) is checked again only once
  // G has moved enough to change that.
  TriangleBvh garment_bvh;
  MatX3 face_normal(nf, 3);
  std::vector<int> candidates;
  std::vector<double> slack;   // how far G may move before b needs checking again
  std::vector<CoverHit> outside;
  if (warm) {
    garment_bvh = warm_->garment_bvh;
    candidates = warm_->end_candidates;
    slack = warm_->end_slack;
  } else {
    garment_bvh = TriangleBvh(start_mesh);
    slack.assign(nb, 0.0);
    Eigen::AlignedBox3d box;
    for (int i = 0; i < n_; ++i) box.extend(Vec3(start.row(i).transpose()));
    const double reach = options.cover_distance_m + kCandidateMargin;
    box.min().array() -= reach;
    box.max().array() += reach;
    for (int b = 0; b < nb; ++b)
      if (box.contains(Vec3(body.V.row(b).transpose()))) candidates.push_back(b);
  }
  // Cells of the movement grid: the reach of a body vertex's test plus G's longest edge.
  double longest_edge = 0;
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      longest_edge = std::max(longest_edge, (start.row(F_(f, k)) - start.row(F_(f, (k + 1) % 3))).norm());
  const double cell = options.cover_distance_m + kCandidateMargin + 1.5 * longest_edge;
  auto detect_outside = [&](const MatX3& X, bool refit, const MovementGrid* moved, bool exact) {
    outside.clear();
    outside_count = 0;
    if (refit) garment_bvh.refit(X);
    for (int f = 0; f < nf; ++f) {
      const Vec3 a = X.row(F_(f, 0)), b = X.row(F_(f, 1)), c = X.row(F_(f, 2));
      const Vec3 n2 = (b - a).cross(c - a);
      const double len = n2.norm();
      face_normal.row(f) = (len > 0 ? Vec3(side[f] * n2 / len) : Vec3::Zero()).transpose();
    }
    size_t kept = 0;
    for (int bv : candidates) {
      const Vec3 q = body.V.row(bv);
      if (moved) slack[bv] -= moved->near(q);
      if (!exact && slack[bv] > 0) {
        candidates[kept++] = bv;
        continue;
      }
      const ClosestPoint cp = garment_bvh.closest(q, options.cover_distance_m + kCandidateMargin);
      candidates[kept++] = bv;
      if (cp.triangle < 0) {   // out of reach until G moves by the margin
        slack[bv] = kCandidateMargin;
        continue;
      }
      const int f = cp.triangle;
      slack[bv] = 0.5 * (cp.distance - options.cover_distance_m);
      if (cp.distance > options.cover_distance_m) continue;
      if (boundary_[F_(f, 0)] || boundary_[F_(f, 1)] || boundary_[F_(f, 2)]) continue;
      const Vec3 nout = face_normal.row(f);
      const Vec3 nbv = body_normals.row(bv);
      // Outside G along its outward normal, in front of the face rather than beside its edge
      // (not a finger beyond a cuff), where the body faces the same way (not a torso vertex
      // next to the inner side of a sleeve), and not by more than a garment cuts into a body
      // (a hand beyond a cuff, a neck above a collar).
      const double out = (q - cp.point).dot(nout);
      slack[bv] = std::max(slack[bv], -0.5 * (out + margin) - kSlackMargin);
      if (out > -margin && out <= options.cover_depth_m && std::abs(out) >= 0.5 * cp.distance &&
          nbv.dot(nout) > 0.5) {
        outside.push_back({bv, f, cp.bary, q + options.offset_m * nbv, out > 0});
        outside_count += out > 0;
      }
    }
    candidates.resize(kept);
  };
  // G through itself (not as given): the layer that was outside at rest moves out over the
  // other (see kNestedReach). Uses garment_bvh and face_normal as detect_outside left them.
  std::vector<CrossingHit> crossing;
  int crossing_count = 0;
  // Only pairs with a triangle that moved since the last test are tested again.
  std::vector<EdgeCrossing> crossings;
  MatX3 crossings_at;   // G where they were found
  if (warm) crossings = warm_->end_crossings, crossings_at = warm_->end_crossings_at;
  auto detect_crossings = [&](const MatX3& X) {
    crossing.clear();
    crossing_count = 0;
    if (!options.resolve_self_crossings) return;
    if (crossings_at.rows() != n_) {
      crossings = self_crossings(garment_bvh);
    } else {
      std::vector<char> moved(n_), moved_face(nf);
      for (int i = 0; i < n_; ++i)
        moved[i] = (X.row(i) - crossings_at.row(i)).squaredNorm() > kStill_m * kStill_m;
      for (int f = 0; f < nf; ++f) moved_face[f] = moved[F_(f, 0)] || moved[F_(f, 1)] || moved[F_(f, 2)];
      std::vector<EdgeCrossing> found = self_crossings(garment_bvh, moved_face.data());
      for (const EdgeCrossing& c : crossings)
        if (!moved[c.a] && !moved[c.b] && !moved_face[c.triangle]) found.push_back(c);
      sort_crossings(found);
      crossings.swap(found);
    }
    crossings_at = X;
    // One hit per moved point: the largest move asked of it.
    std::unordered_map<long long, std::pair<size_t, double>> hit_of;   // key -> (hit, move)
    auto add = [&](long long key, const Eigen::Vector3i& vertex, const Vec3& weight,
                   const Vec3& target, double move) {
      const auto [found, fresh] = hit_of.try_emplace(key, crossing.size(), move);
      if (fresh) {
        crossing.push_back({key, vertex, weight, target});
      } else if (move > found->second.second) {
        crossing[found->second.first] = {key, vertex, weight, target};
        found->second.second = move;
      }
    };
    for (const EdgeCrossing& c : crossings) {
      const int t = c.triangle;
      if (designed_crossing_[c.a] || designed_crossing_[c.b] || designed_crossing_[F_(t, 0)] ||
          designed_crossing_[F_(t, 1)] || designed_crossing_[F_(t, 2)])
        continue;
      // Inside the body (parts of it cutting into each other) the body's fixes rule.
      const Vec3 point = (1 - c.t) * X.row(c.a).transpose() + c.t * X.row(c.b).transpose();
      if (body_inside.signed_distance(point) < 0) continue;
      // Nested at rest: the edge wholly on one side of the triangle, near it. Parts that were
      // apart (a sleeve pressed into the side) have no such order, and are left alone.
      const Vec3 r0 = rest_V_.row(F_(t, 0)), r1 = rest_V_.row(F_(t, 1)), r2 = rest_V_.row(F_(t, 2));
      const Vec3 rest_out = side[size_t(t)] * (r1 - r0).cross(r2 - r0);
      const Vec3 rest_a = rest_V_.row(c.a), rest_b = rest_V_.row(c.b);
      const double ra = (rest_a - r0).dot(rest_out), rb = (rest_b - r0).dot(rest_out);
      Vec3 cp, bary;
      if (!(ra * rb > 0) || closest_point_on_triangle(0.5 * (rest_a + rest_b), r0, r1, r2, cp, bary) >=
                                kNestedReach * kNestedReach)
        continue;
      const Vec3 n = face_normal.row(t);
      if (!(n.squaredNorm() > 0.5)) continue;
      ++crossing_count;
      // p: the end of the edge now on the other side of the triangle than at rest.
      const Vec3 x0 = X.row(F_(t, 0)), x1 = X.row(F_(t, 1)), x2 = X.row(F_(t, 2));
      const bool outer = ra > 0;   // the edge's layer lay outside the triangle's
      const double sa = (X.row(c.a).transpose() - x0).dot(n);
      const int p = (sa > 0) != outer ? c.a : c.b;
      const Vec3 xp = X.row(p);
      const double need = std::abs((xp - x0).dot(n)) + options.offset_m;
      if (outer) {   // p goes back out over the triangle
        add(p, Eigen::Vector3i(p, -1, -1), Vec3(1, 0, 0), xp + need * n, need);
      } else {       // the triangle's point under p goes out over it
        Vec3 q, qb;
        closest_point_on_triangle(xp, x0, x1, x2, q, qb);
        add(n_ + (long long)t * n_ + p, Eigen::Vector3i(F_(t, 0), F_(t, 1), F_(t, 2)), qb, q + need * n, need);
      }
    }
  };
  if (warm) {
    outside = warm_->outside;
    outside_count = warm_->outside_count;
    crossing = warm_->crossing;
    crossing_count = int(crossing.size());
  } else {
    detect_outside(start, false, nullptr, true);
    detect_crossings(start);
    warm_ = std::make_unique<WarmStart>();
    WarmStart& w = *warm_;
    w.start = start;
    w.body_data = body.V.data();
    w.body_rows = body.V.rows();
    w.search_radius_m = options.search_radius_m;
    w.cover_distance_m = options.cover_distance_m;
    w.cover_depth_m = options.cover_depth_m;
    w.offset_m = options.offset_m;
    w.resolve_self_crossings = options.resolve_self_crossings;
    w.start_closest = start_closest;
    w.inside = inside;
    w.inside_count = inside_count;
    w.side = side;
    w.outward = outward;
    w.pairs = pairs;
    w.garment_bvh = garment_bvh;
    w.outside = outside;
    w.outside_count = outside_count;
    w.crossing = crossing;
  }
  rep.garment_inside_start = inside_count;
  rep.body_outside_start = outside_count;
  rep.self_crossings_start = crossing_count;
  timer.lap(rep.ms_detect);

  // For each hit: (deepest depth among hits of its patch within kPatchRadius) - own depth.
  std::vector<int> hit_of(n_, -1), seen(n_, -1), queue;
  auto patch_shift = [&](const std::vector<InsideHit>& hits, const MatX3& X) {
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
  };

  std::vector<int> pen_of(n_, -1), cover_of(nb, -1);
  VecX vertex_shift = VecX::Zero(n_);
  std::vector<SurfaceConstraint> pen, cover, apart;
  std::unordered_map<long long, int> apart_of;
  if (warm) {
    pen = warm_->pen;
    cover = warm_->cover;
    apart = warm_->apart;
    pen_of = warm_->pen_of;
    cover_of = warm_->cover_of;
    apart_of = warm_->apart_of;
  }
  MatX3 X = start;
  MatX3 detected_at = warm ? warm_->end_x : start;   // G where the outside tests last ran
  // Where constraints fight (an arm pressed against the torso) the iteration can oscillate
  // instead of converging: the pass with the fewest penetrations is the result.
  MatX3 best_x;
  int best_count = std::numeric_limits<int>::max(), best_inside = 0, best_outside = 0;
  int best_crossings = std::numeric_limits<int>::max();
  int fewest_crossings = std::numeric_limits<int>::max(), stalled = 0;
  // Small features (a nipple, toes under coarse cloth) can take more passes than most fits;
  // where constraints pile up instead (a bent elbow) late passes fold the cloth. So passes
  // past fold_free_after go on only while they flip no more faces than it did.
  int flipped_at_cap = 0;
  bool folding = false;
  for (int it = 0; it < max_iterations; ++it) {
    // A warm start solves first with the constraints it inherited (the start's penetrations
    // are what they fixed).
    const bool inherited = warm && it == 0;
    // Crossings of G through itself keep the passes going while they get fewer.
    if (crossing_count < fewest_crossings) fewest_crossings = crossing_count, stalled = 0;
    else ++stalled;
    if (!inherited && inside_count == 0 && outside_count == 0 &&
        (crossing_count == 0 || stalled > kCrossingPatience) && (it > 0 || fixed.empty()))
      break;
    if (inherited) {
      inside.clear();
      outside.clear();
    }
    // §5.3: new penetrations get a constraint; ones that persist are pulled harder. Earlier
    // constraints stay, so that what was fixed stays fixed (no oscillation).
    //
    // A penetrating patch of G moves out as a whole, by the depth of its deepest part nearby:
    // each vertex goes to its closest body point plus that difference, so that folds and
    // ruffles cutting into the body keep their shape instead of being flattened onto it.
    const std::vector<double> shift = patch_shift(inside, X);
    for (size_t h = 0; h < inside.size(); ++h) vertex_shift[inside[h].vertex] = shift[h];
    for (size_t h = 0; h < inside.size(); ++h) {
      const InsideHit& hit = inside[h];
      const Vec3 target = hit.surface + shift[h] * hit.normal;
      int& k = pen_of[hit.vertex];
      if (k < 0) {
        k = int(pen.size());
        pen.push_back({Eigen::Vector3i(hit.vertex, -1, -1), Vec3(1, 0, 0), target,
                       options.penetration_weight});
      } else {
        pen[k].target = target;
        if (hit.depth > 0) pen[k].lambda = std::min(kGrowth * pen[k].lambda, kMaxPenetrationWeight);
      }
    }
    for (const auto& h : outside) {
      int& k = cover_of[h.body_vertex];
      // Where that point of G belongs to a patch moving out, it moves out with it.
      double patch = 0;
      for (int j = 0; j < 3; ++j) patch += h.bary[j] * vertex_shift[F_(h.triangle, j)];
      const SurfaceConstraint c{
          Eigen::Vector3i(F_(h.triangle, 0), F_(h.triangle, 1), F_(h.triangle, 2)), h.bary,
          h.target + patch * Vec3(body_normals.row(h.body_vertex).transpose()),
          options.penetration_weight};
      if (k < 0) {
        k = int(cover.size());
        cover.push_back(c);
      } else {
        const double lambda = h.penetrating ? std::min(kGrowth * cover[k].lambda, kMaxPenetrationWeight)
                                            : cover[k].lambda;
        cover[k] = c;
        cover[k].lambda = lambda;
      }
    }
    for (const auto& hit : inside) vertex_shift[hit.vertex] = 0;
    for (const auto& h : crossing) {
      const auto [found, fresh] = apart_of.try_emplace(h.key, int(apart.size()));
      if (fresh) {
        apart.push_back({h.vertex, h.weight, h.target, kApartWeight * options.laplacian_weight});
      } else {
        SurfaceConstraint& c = apart[size_t(found->second)];
        c = {h.vertex, h.weight, h.target, std::min(kGrowth * c.lambda, kMaxPenetrationWeight)};
      }
    }

    // Normal equations of beta ||L x - L start||^2 + mu ||x - start||^2 + sum lambda ||A x - b||^2
    // (Eq. 4 with T_i = I), for the displacement u = x - start:
    // (beta L^T L + mu I + A^T Lambda A) u = A^T Lambda (b - A start). Same pattern every time:
    // numeric factorization only, and only when more than a few constraints changed since the
    // last one. A^T Lambda A is lambda w w^T summed over the constraints, so the changes are
    // the differences of the weights per w: rank-one terms on the factors (a late pass
    // re-weights a handful; an edit's first pass starts from the last call's factors).
    const double beta = options.laplacian_weight;
    const double anchor = std::max(options.anchor_weight, kRegularization);
    std::vector<RankOneTerm> weights = constraint_weights(fixed, pen, cover, apart);
    std::vector<RankOneTerm> terms;
    bool refactor = !(factored_.valid && factored_.beta == beta && factored_.anchor == anchor);
    if (!refactor) {
      terms = weight_changes(factored_.weights, weights);
      const int unknown = updated_solver_.unknown_terms(terms);
      refactor = terms.size() > kMaxUpdateTerms || unknown > options.max_new_update_terms ||
                 updated_solver_.kept_terms() + unknown > kMaxKeptTerms;
    }
    auto right_hand_side = [&] {
      MatX3 rhs = MatX3::Zero(n_, 3);
      auto add = [&](const SurfaceConstraint& c) {
        Vec3 r = c.target;
        for (int k = 0; k < 3; ++k)
          if (c.vertex[k] >= 0) r -= c.weight[k] * start.row(c.vertex[k]).transpose();
        for (int k = 0; k < 3; ++k)
          if (c.vertex[k] >= 0) rhs.row(c.vertex[k]) += (c.lambda * c.weight[k] * r).transpose();
      };
      for (const auto& c : fixed) add(c);
      for (const auto& c : pen) add(c);
      for (const auto& c : cover) add(c);
      for (const auto& c : apart) add(c);
      return rhs;
    };
    MatX3 u;
    if (refactor || !updated_solver_.solve(solver_, terms, right_hand_side(), u)) {
      std::transform(K0_.valuePtr(), K0_.valuePtr() + K0_.nonZeros(), K_.valuePtr(),
                     [beta](double v) { return beta * v; });
      for (int i = 0; i < n_; ++i) K_.valuePtr()[diagonal_[i]] += anchor;
      for (const auto& w : weights) add_constraint_terms({w.vertex, w.weight, Vec3::Zero(), w.delta});
      factored_.valid = false;
      solver_.factorize(K_);
      if (solver_.info() != Eigen::Success)
        throw Error(Status::solver_failed, "the local adjustment system could not be factorized");
      factored_ = {true, beta, anchor, std::move(weights)};
      updated_solver_.reset();
      ++rep.factorizations;
      u = solver_.solve(right_hand_side());
    }
    if (!u.allFinite())
      throw Error(Status::solver_failed, "the local adjustment solve gave non-finite positions");
    X = start + u;
    rep.iterations = it + 1;
    timer.lap(rep.ms_solve);

    // Detect on the new positions: body vertices whose slack G's move nearby has not used up
    // are skipped (an edit moves G only near its region or girth). The last pass is exact.
    const bool exact = it + 1 == max_iterations || it + 1 == options.fold_free_after;
    detect_inside(X, false);
    timer.lap(rep.ms_detect);
    const MovementGrid grid(detected_at, X, cell);
    detect_outside(X, true, &grid, exact);
    detect_crossings(X);
    detected_at = X;
    timer.lap(rep.ms_detect);
    if (it + 1 >= options.fold_free_after && it + 1 < max_iterations) {
      const int flips = flipped_faces(F_, rest_V_, X);   // against G as given
      if (it + 1 == options.fold_free_after) {
        flipped_at_cap = flips;
      } else if (flips > flipped_at_cap) {
        folding = true;   // this pass is not a candidate
        break;
      }
    }
    // The fewest penetrations of the body, then the fewest crossings of G through itself.
    const int count = inside_count + outside_count;
    if (count < best_count || (count == best_count && crossing_count <= best_crossings)) {
      best_count = count;
      best_crossings = crossing_count;
      best_x = X;
      best_inside = inside_count;
      best_outside = outside_count;
    }
  }
  if (best_x.rows() == n_ &&
      (folding || inside_count + outside_count > best_count ||
       (inside_count + outside_count == best_count && crossing_count > best_crossings))) {
    X = best_x;
    inside_count = best_inside;
    outside_count = best_outside;
    crossing_count = best_crossings;
  }
  warm_->pen = pen;
  warm_->cover = cover;
  warm_->apart = apart;
  warm_->pen_of = pen_of;
  warm_->cover_of = cover_of;
  warm_->apart_of = apart_of;
  warm_->end_crossings = crossings;
  warm_->end_crossings_at = crossings_at;
  warm_->end_x = detected_at;
  warm_->end_last_x = last_x;
  warm_->end_sd = last_sd;
  warm_->end_candidates = candidates;
  warm_->end_slack = slack;
  rep.converged = inside_count == 0 && outside_count == 0;
  rep.garment_inside = inside_count;
  rep.body_outside = outside_count;
  rep.penetration_constraints = int(pen.size());
  rep.cover_constraints = int(cover.size());
  rep.self_crossings = crossing_count;
  rep.apart_constraints = int(apart.size());
  return X;
}

}  // namespace gf
