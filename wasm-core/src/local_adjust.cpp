#include "local_adjust.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "adjust_state.h"
#include "metrics.h"
#include "self_crossing.h"

#include "disjoint_sets.h"

namespace gf {

namespace {

// Least anchor: keeps the normal equations positive definite on pieces of G that carry no
// constraint (they then stay where they are).
constexpr double kRegularization = 1e-9;
// Changed constraints up to which a pass solves with the factors it has (rank-one terms; new
// ones: AdjustOptions::max_new_update_terms): all of them make a dense system of their count.
constexpr size_t kMaxUpdateTerms = 256;
// ... and what is kept for them across passes and edits (their dense system grows as its square).
constexpr int kMaxKeptTerms = 1024;
// Smoothed copy for the matching normals (§5.2): 5 implicit steps of 2 squared edge lengths.
constexpr int kSmoothingIterations = 5;
constexpr double kSmoothingStep = 2.0;
// The intersection curve of layers of G modelled through each other slides over both as they
// move: this many rings around it are left alone too.
constexpr int kDesignedCrossingRings = 2;
// Passes go on for crossings of G through itself while they get fewer, or for this many more.
constexpr int kCrossingPatience = 3;
// ... and for edge contacts (edge_contact.h) likewise.
constexpr int kEdgePatience = 2;

// 1 up to full, smoothly down to 0 at none.
double contact_fade(double d, double full, double none) {
  if (d <= full) return 1.0;
  if (d >= none) return 0.0;
  const double x = (none - d) / (none - full);
  return x * x * (3 - 2 * x);
}

// The constraints' lambda summed per w (their part of the system), sorted by w.
std::vector<RankOneTerm> constraint_weights(const std::vector<SurfaceConstraint>& fixed,
                                           const std::vector<SurfaceConstraint>& pen,
                                           const std::vector<SurfaceConstraint>& cover,
                                           const std::vector<SurfaceConstraint>& apart,
                                           const std::vector<SurfaceConstraint>& edge) {
  std::vector<RankOneTerm> w;
  w.reserve(fixed.size() + pen.size() + cover.size() + apart.size() + edge.size());
  for (const auto* list : {&fixed, &pen, &cover, &apart, &edge})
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

namespace {

void check_adjust_inputs(int n, const MatX3& start, const TriMesh& body, const InsideTest& body_inside,
                         const MatX3& body_normals, const VecX& region_t, const AdjustOptions& options,
                         const std::vector<SurfaceConstraint>& extra) {
  if (start.rows() != n)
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
      if (c.vertex[k] >= n || c.vertex[k] < -1 || !c.target.allFinite() || !(c.lambda >= 0))
        throw Error(Status::invalid_argument, "a surface constraint is out of range or not finite");
}

}  // namespace

MatX3 LocalAdjuster::adjust(const MatX3& start, const TriMesh& body, const InsideTest& body_inside,
                            const MatX3& body_normals, const VecX& region_t,
                            const AdjustOptions& options,
                            const std::vector<SurfaceConstraint>& extra, AdjustReport* report,
                            const BodyOuterSurface* outer) {
  if (!ready_) throw Error(Status::not_ready, "local adjustment was run before precompute");
  check_adjust_inputs(n_, start, body, body_inside, body_normals, region_t, options, extra);
  AdjustReport local_report;
  AdjustReport& rep = report ? *report : local_report;
  rep = AdjustReport{};
  LapTimer timer;
  const int max_iterations = std::clamp(options.max_iterations, 1, 100);
  const int nf = int(F_.rows());
  // Cells of the movement grid: the reach of a body vertex's test plus G's longest edge.
  double longest_edge = 0;
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k)
      longest_edge = std::max(longest_edge, (start.row(F_(f, k)) - start.row(F_(f, (k + 1) % 3))).norm());
  if (outer && (int(outer->buried_vertex.size()) != body.V.rows() ||
                int(outer->buried_triangle.size()) != body.F.rows()))
    throw Error(Status::invalid_argument, "the body's outer surface is of another mesh");
  const AdjustCall call{start, body, body_inside, body_normals, options, rep, 0.5 * options.offset_m,
                        candidate_reach(options) + 1.5 * longest_edge, outer};
  // Buried skin is no place to load the cloth onto: a match there pulls it into the part that
  // buries that skin.
  VecX outer_t;
  if (outer && outer->any() && region_t.size() == body.V.rows()) {
    outer_t = region_t;
    for (int v = 0; v < outer_t.size(); ++v)
      if (outer->vertex_buried(v)) outer_t[v] = 0;
  }

  // An edit of the loading regions or girths starts where the last call left off: its state.
  const bool warm = warm_ && warm_->matches(start, body, options) && warm_->outer == outer;
  rep.warm_start = warm;
  std::unique_ptr<AdjustState> state = warm ? std::move(warm_) : std::make_unique<AdjustState>();
  warm_.reset();   // a call that fails leaves no state to start from
  AdjustState& s = *state;
  if (warm) {
    s.found = s.start_found;
    s.found.crossing_count = int(s.found.crossing.size());
    set_loading_weights(s.pairs, body, outer_t.size() ? outer_t : region_t);
  } else {
    test_start(call, s, outer_t.size() ? outer_t : region_t, timer);
  }
  rep.garment_inside_start = s.found.inside_count;
  rep.body_outside_start = s.found.outside_count;
  rep.self_crossings_start = s.found.crossing_count;
  const std::vector<SurfaceConstraint> fixed = fixed_constraints(call, s, extra);
  timer.lap(rep.ms_match);

  MatX3 X = start;
  // Where constraints fight (an arm pressed against the torso) the iteration can oscillate
  // instead of converging: the pass with the fewest penetrations is the result.
  MatX3 best_x;
  int best_count = std::numeric_limits<int>::max(), best_inside = 0, best_outside = 0;
  int best_crossings = std::numeric_limits<int>::max();
  int fewest_crossings = std::numeric_limits<int>::max(), stalled = 0;
  int fewest_edges = std::numeric_limits<int>::max(), edges_stalled = 0;
  // Small features (a nipple, toes under coarse cloth) can take more passes than most fits;
  // where constraints pile up instead (a bent elbow) late passes fold the cloth. So passes
  // past fold_free_after go on only while they flip no more faces than it did.
  int flipped_at_cap = 0;
  bool folding = false;
  Detections& found = s.found;
  for (int it = 0; it < max_iterations; ++it) {
    // A warm start solves first with the constraints it inherited (the start's penetrations
    // are what they fixed).
    const bool inherited = warm && it == 0;
    // Crossings of G through itself keep the passes going while they get fewer.
    if (found.crossing_count < fewest_crossings) fewest_crossings = found.crossing_count, stalled = 0;
    else ++stalled;
    if (found.edge_count < fewest_edges) fewest_edges = found.edge_count, edges_stalled = 0;
    else if (found.edge_count > 0) ++edges_stalled;
    if (!inherited && found.inside_count == 0 && found.outside_count == 0 &&
        (found.crossing_count == 0 || stalled > kCrossingPatience) &&
        (found.edge_count == 0 || edges_stalled > kEdgePatience) && (it > 0 || fixed.empty()))
      break;
    if (inherited) {
      found.inside.clear();
      found.outside.clear();
      found.edge.clear();
      found.edges_tested = false;
    }
    add_penetration_constraints(call, s, X);
    X = start + solve(call, s, fixed);
    rep.iterations = it + 1;
    timer.lap(rep.ms_solve);

    // Detect on the new positions: body vertices whose slack G's move nearby has not used up
    // are skipped (an edit moves G only near its region or girth). The last pass is exact.
    const bool exact = it + 1 == max_iterations || it + 1 == options.fold_free_after;
    detect_inside(call, s, X, false);
    detect_outside(call, s, X, true, true, exact);
    detect_crossings(call, s);
    s.found.edge.clear();
    s.found.edge_count = 0;
    s.found.edges_tested = false;
    if (options.resolve_edge_contacts && options.edge_contact_passes && found.inside_count == 0 &&
        found.outside_count == 0)
      detect_edge_contacts(call, s, X);
    s.detected_at = X;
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
    const int count = found.inside_count + found.outside_count;
    if (count < best_count || (count == best_count && found.crossing_count <= best_crossings)) {
      best_count = count;
      best_crossings = found.crossing_count;
      best_x = X;
      best_inside = found.inside_count;
      best_outside = found.outside_count;
    }
  }
  int inside_count = found.inside_count, outside_count = found.outside_count;
  int crossing_count = found.crossing_count;
  if (best_x.rows() == n_ &&
      (folding || inside_count + outside_count > best_count ||
       (inside_count + outside_count == best_count && crossing_count > best_crossings))) {
    X = best_x;
    inside_count = best_inside;
    outside_count = best_outside;
    crossing_count = best_crossings;
  }
  if (options.resolve_edge_contacts) {
    X = settle_edge_contacts(call, s, X);
    timer.lap(rep.ms_detect);
  }
  rep.converged = inside_count == 0 && outside_count == 0;
  rep.garment_inside = inside_count;
  rep.body_outside = outside_count;
  rep.penetration_constraints = int(s.pen.size());
  rep.cover_constraints = int(s.cover.size());
  rep.self_crossings = crossing_count;
  rep.apart_constraints = int(s.apart.size());
  warm_ = std::move(state);
  return X;
}

// The tests of the start (a call that does not start warm): penetrations both ways, G's
// outward side, the matching pairs (§5.2), and the state of the incremental tests.
void LocalAdjuster::test_start(const AdjustCall& call, AdjustState& s, const VecX& region_t, LapTimer& timer) {
  const MatX3& start = call.start;
  const TriMesh& body = call.body;
  const AdjustOptions& options = call.options;
  const int nb = int(body.V.rows());
  s.start = start;
  s.body_data = body.V.data();
  s.body_rows = body.V.rows();
  s.search_radius_m = options.search_radius_m;
  s.cover_distance_m = options.cover_distance_m;
  s.cover_depth_m = options.cover_depth_m;
  s.offset_m = options.offset_m;
  s.resolve_self_crossings = options.resolve_self_crossings;
  s.resolve_edge_contacts = options.resolve_edge_contacts;
  s.edge_contact_passes = options.edge_contact_passes;
  s.outer = call.outer;
  s.last_sd = VecX::Constant(n_, -1.0);
  s.last_x = start;
  s.start_closest.assign(n_, ClosestPoint());
  s.pen_of.assign(n_, -1);
  s.cover_of.assign(nb, -1);
  s.hit_of.assign(n_, -1);
  s.seen.assign(n_, -1);
  s.vertex_shift = VecX::Zero(n_);
  detect_inside(call, s, start, true);
  timer.lap(call.report.ms_detect);

  s.side = outward_sides(call, s);
  // §5.2: matching pairs from the aligned garment, with normals of its smoothed copy (turned
  // outward); the pairs in loading regions pull G onto the body with the weights of Eq. 8.
  MatX3 normals = flow_.smoothed_normals(start, kSmoothingIterations);
  {
    const int nf = int(F_.rows());
    VecX vertex_side = VecX::Zero(n_);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k) vertex_side[F_(f, k)] += s.side[f];
    for (int i = 0; i < n_; ++i)
      if (vertex_side[i] < 0) normals.row(i) *= -1.0;
  }
  s.outward = normals;
  aim_along_garment(call, s, start);
  timer.lap(call.report.ms_match);
  const TriMesh start_mesh{start, F_};
  s.pairs = match_garment_to_body(start_mesh, normals, body, call.body_normals, call.body_bvh(), region_t,
                                  options.search_radius_m);
  timer.lap(call.report.ms_match);

  s.garment_bvh = TriangleBvh(start_mesh);
  s.face_normal.resize(F_.rows(), 3);
  s.slack.assign(nb, 0.0);
  Eigen::AlignedBox3d box;
  for (int i = 0; i < n_; ++i) box.extend(Vec3(start.row(i).transpose()));
  const double reach = candidate_reach(options);
  box.min().array() -= reach;
  box.max().array() += reach;
  // Skin buried inside another part of the body is not to be covered (body_outer_surface.h).
  for (int b = 0; b < nb; ++b)
    if (box.contains(Vec3(body.V.row(b).transpose())) && !call.buried_vertex(b)) s.candidates.push_back(b);
  detect_outside(call, s, start, false, false, true);
  detect_crossings(call, s);
  // Edge contacts where the vertex tests found nothing (else their fixes come first: a
  // ruffle cutting into the body moves out as a patch).
  if (options.resolve_edge_contacts && options.edge_contact_passes && s.found.inside_count == 0 &&
      s.found.outside_count == 0)
    detect_edge_contacts(call, s, start, false);   // no clearances: the first solve moves most of G farther
  s.detected_at = start;
  s.start_found = s.found;
}

// Outward side of G's faces: away from the body. Each consistently oriented patch by an
// area-weighted vote of its faces against the body normal at their vertices' closest body
// points; a face near the body that clearly disagrees with its patch (the upper layer of a
// folded collar or lapel, which faces the body) follows the body instead.
std::vector<double> LocalAdjuster::outward_sides(const AdjustCall& call, const AdjustState& s) const {
  const MatX3& start = call.start;
  const int nf = int(F_.rows());
  MatX3 closest_normal = MatX3::Zero(n_, 3);
  for (int i = 0; i < n_; ++i)
    if (s.start_closest[i].triangle >= 0)
      closest_normal.row(i) = interpolated_normal(call.body.F, call.body_normals, s.start_closest[i].triangle,
                                                  s.start_closest[i].bary).transpose();
  std::vector<double> vote(patches_, 0.0), face_cos(nf, 0.0);
  std::vector<char> face_near(nf, 0);
  for (int f = 0; f < nf; ++f) {
    const Vec3 a = start.row(F_(f, 0)), b = start.row(F_(f, 1)), c = start.row(F_(f, 2));
    const Vec3 n2 = (b - a).cross(c - a);   // 2 area
    Vec3 nh = Vec3::Zero();
    double dmin = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
      nh += closest_normal.row(F_(f, k)).transpose();
      dmin = std::min(dmin, s.start_closest[F_(f, k)].distance);
    }
    const double w = n2.dot(nh);
    vote[patch_[f]] += w;
    const double len = n2.norm() * nh.norm();
    face_cos[f] = len > 0 ? w / len : 0.0;
    face_near[f] = dmin < call.options.cover_distance_m;
  }
  std::vector<double> side(nf);
  for (int f = 0; f < nf; ++f) {
    side[f] = vote[patch_[f]] < 0 ? -1.0 : 1.0;
    if (face_near[f] && std::abs(face_cos[f]) > 0.5) side[f] = face_cos[f] < 0 ? -1.0 : 1.0;
  }
  return side;
}

// Constraints kept through all passes: the girth targets (`extra`, §5.4, with the paper's
// lambda relative to a unit detail term) and the loading pairs (§5.2, Eq. 8 weights).
std::vector<SurfaceConstraint> LocalAdjuster::fixed_constraints(const AdjustCall& call, const AdjustState& s,
                                                                const std::vector<SurfaceConstraint>& extra) const {
  const AdjustOptions& options = call.options;
  const MatchingPairs& pairs = s.pairs;
  std::vector<SurfaceConstraint> fixed = extra;
  for (auto& c : fixed) c.lambda *= options.laplacian_weight;
  for (int i = 0; i < n_; ++i) {
    if (!(pairs.weight[i] > 0)) continue;
    // §5.1 asks loading regions to be in contact; a garment designed to stand off the body
    // there (a loose jacket) is left alone rather than shrunk onto it.
    const double gap = (pairs.point.row(i) - call.start.row(i)).norm();
    const double fade = contact_fade(gap, options.contact_full_m, options.contact_none_m);
    if (!(fade > 0)) continue;
    const Vec3 nh = interpolated_normal(call.body.F, call.body_normals, pairs.triangle[i], pairs.bary.row(i));
    // Onto the body along its normal at p_i: the pair sets how far the vertex is from the
    // body, not where it slides to (tangential pulls from neighbouring pairs stretch G).
    const Vec3 v = call.start.row(i).transpose();
    const Vec3 p = pairs.point.row(i).transpose() + options.offset_m * nh;
    fixed.push_back({Eigen::Vector3i(i, -1, -1), Vec3(1, 0, 0), Vec3(v + (p - v).dot(nh) * nh),
                     options.loading_weight * fade * pairs.weight[i]});
    ++call.report.loading_constraints;
  }
  return fixed;
}

// Normal equations of beta ||L x - L start||^2 + mu ||x - start||^2 + sum lambda ||A x - b||^2
// (Eq. 4 with T_i = I), for the displacement u = x - start:
// (beta L^T L + mu I + A^T Lambda A) u = A^T Lambda (b - A start). Same pattern every time:
// numeric factorization only, and only when more than a few constraints changed since the
// last one. A^T Lambda A is lambda w w^T summed over the constraints, so the changes are
// the differences of the weights per w: rank-one terms on the factors (a late pass
// re-weights a handful; an edit's first pass starts from the last call's factors).
MatX3 LocalAdjuster::solve(const AdjustCall& call, const AdjustState& s,
                           const std::vector<SurfaceConstraint>& fixed) {
  const AdjustOptions& options = call.options;
  const MatX3& start = call.start;
  const double beta = options.laplacian_weight;
  const double anchor = std::max(options.anchor_weight, kRegularization);
  std::vector<RankOneTerm> weights = constraint_weights(fixed, s.pen, s.cover, s.apart, s.edge);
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
    for (const auto& c : s.pen) add(c);
    for (const auto& c : s.cover) add(c);
    for (const auto& c : s.apart) add(c);
    for (const auto& c : s.edge) add(c);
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
    ++call.report.factorizations;
    u = solver_.solve(right_hand_side());
  }
  if (!u.allFinite())
    throw Error(Status::solver_failed, "the local adjustment solve gave non-finite positions");
  return u;
}

}  // namespace gf
