#include "fit.h"

#include <algorithm>
#include <cmath>
#include <sstream>

#include "garment_skeleton.h"
#include "loading_regions.h"
#include "mesh_geometry.h"
#include "report.h"

namespace gf {

namespace {

using Clock = std::chrono::steady_clock;

// Weight of girth-target constraints (§5.4). The paper's 5 is for its own scaling; against our
// detail term and the anchor to the aligned garment, 5 leaves a +4 cm target 0.6 cm short and
// 40 meets +2/+4/+8 cm targets within 0.4 mm on the procedural cylinder, while still bowing to penetration fixes.
constexpr double kGirthLambda = 40.0;

// The fit warns that the body cuts into itself when penetrations or cloth edges across the body
// exceed these (the bounds of docs/metrics.md) and at least kCutTriangles buried body triangles
// lie within kCutReach_m of the garment (a few, between touching fingers, are harmless).
constexpr double kPenetrationNote = 0.005;
constexpr int kCrossingNote = 3;
constexpr int kCutTriangles = 20;
constexpr double kCutReach_m = 0.02;

double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

void check_mesh(const TriMesh& m, const char* what) {
  if (m.V.rows() == 0) throw Error(Status::invalid_argument, std::string(what) + " has no vertices");
  if (m.F.rows() == 0) throw Error(Status::invalid_argument, std::string(what) + " has no faces");
  if (!m.V.allFinite())
    throw Error(Status::invalid_argument, std::string(what) + " has NaN or infinite coordinates");
  if (m.F.minCoeff() < 0 || m.F.maxCoeff() >= m.V.rows())
    throw Error(Status::invalid_argument, std::string(what) + " has face indices out of range");
  for (int f = 0; f < m.F.rows(); ++f) {
    const Vec3 a = m.V.row(m.F(f, 0)), b = m.V.row(m.F(f, 1)), c = m.V.row(m.F(f, 2));
    if ((b - a).cross(c - a).squaredNorm() > 1e-24) return;
  }
  throw Error(Status::degenerate_input, std::string(what) + " has only zero-area faces");
}

void check_skeleton_shape(const MatX3& head, const MatX3& tail, int joints, const char* what) {
  if (head.rows() != joints || tail.rows() != joints)
    throw Error(Status::invalid_argument,
                std::string(what) + " has " + std::to_string(head.rows()) +
                    " joints, the body skeleton has " + std::to_string(joints));
  if (!head.allFinite() || !tail.allFinite())
    throw Error(Status::invalid_argument, std::string(what) + " has NaN or infinite joints");
}

double mean_edge_length(const TriMesh& m) {
  const auto edges = mesh_edges(m.F);
  double sum = 0;
  for (const auto& e : edges) sum += (m.V.row(e[0]) - m.V.row(e[1])).norm();
  return edges.empty() ? 0.0 : sum / double(edges.size());
}

// Whether a skeleton has exactly these joints: a drag preview has aligned the garment to the
// skeleton the release then sets again, and that alignment stays (bit-identical input).
bool same_joints(const Skeleton& s, const MatX3& head, const MatX3& tail) {
  return s.head.rows() == head.rows() && s.tail.rows() == tail.rows() && s.head == head &&
         s.tail == tail;
}

Eigen::AlignedBox3d bounds(const MatX3& V) {
  Eigen::AlignedBox3d box;
  for (int i = 0; i < V.rows(); ++i) box.extend(Vec3(V.row(i)));
  return box;
}

}  // namespace

void Fitter::set_body(TriMesh body) {
  check_mesh(body, "body");
  warnings_.clear();
  body_ = std::move(body);
  if (!regions_given_) region_t_.resize(0);
  invalidate(Step::support);
  invalidate(Step::prepare);
}

void Fitter::set_body_skeleton(Skeleton skeleton) {
  const int n = skeleton.size();
  if (n == 0) throw Error(Status::invalid_argument, "body skeleton has no joints");
  check_skeleton_shape(skeleton.head, skeleton.tail, n, "body skeleton");
  for (int i = 0; i < n; ++i)
    if (skeleton.parent[i] >= i || skeleton.parent[i] < -1)
      throw Error(Status::invalid_argument, "body skeleton joint " + std::to_string(i) +
                                                " has parent " + std::to_string(skeleton.parent[i]) +
                                                ": parents must come before their children");
  if (!skeleton.rotation.empty()) {
    if (int(skeleton.rotation.size()) != n)
      throw Error(Status::invalid_argument, "body skeleton rotations do not match the joint count");
    for (int i = 0; i < n; ++i) {
      Quat& q = skeleton.rotation[i];
      const double norm = q.norm();
      if (!std::isfinite(norm) || std::abs(norm - 1) > 1e-3)
        throw Error(Status::invalid_argument, "body skeleton joint " + std::to_string(i) +
                                                  " has a rotation that is not a unit quaternion");
      q.normalize();
    }
  }
  body_skeleton_ = std::move(skeleton);
  if (!garment_skeleton_set_) garment_skeleton_ = body_skeleton_;
  if (garment_skeleton_.size() != n) {
    garment_skeleton_ = body_skeleton_;
    garment_skeleton_set_ = false;
  }
  if (!regions_given_) region_t_.resize(0);
  invalidate(Step::support_regions);
  invalidate(Step::prepare);
}

void Fitter::add_under_layer(TriMesh layer) {
  check_mesh(layer, "under layer");
  under_.push_back(std::move(layer));
  invalidate(Step::support);
}

void Fitter::clear_under_layers() {
  under_.clear();
  invalidate(Step::support);
}

void Fitter::set_garment(TriMesh garment) {
  check_mesh(garment, "garment");
  garment_ = std::move(garment);
  rest_garment_.reset();
  invalidate(Step::prepare);
}

void Fitter::set_garment_skeleton(const MatX3& head, const MatX3& tail) {
  if (body_skeleton_.size() == 0)
    throw Error(Status::not_ready, "set the body skeleton before the garment skeleton");
  check_skeleton_shape(head, tail, body_skeleton_.size(), "garment skeleton");
  const bool same = garment_skeleton_set_ && same_joints(garment_skeleton_, head, tail);
  garment_skeleton_ = body_skeleton_;
  garment_skeleton_.head = head;
  garment_skeleton_.tail = tail;
  garment_skeleton_set_ = true;
  embedding_ = Embedding{garment_skeleton_, std::vector<bool>(head.rows(), true)};
  if (!same) invalidate(Step::deformer);
}

const Embedding& Fitter::auto_garment_skeleton(const MatX3* rest_head, const MatX3* rest_tail,
                                               const MatX3* rest_body) {
  require_inputs();
  Skeleton copy = body_skeleton_;
  if (rest_head || rest_tail) {
    if (!rest_head || !rest_tail)
      throw Error(Status::invalid_argument, "a rest skeleton needs both heads and tails");
    check_skeleton_shape(*rest_head, *rest_tail, body_skeleton_.size(), "rest skeleton");
    copy.head = *rest_head;
    copy.tail = *rest_tail;
  }
  std::unique_ptr<InsideTest> rest_inside;
  if (rest_body) {
    if (!rest_head) throw Error(Status::invalid_argument, "a rest body needs its rest skeleton");
    if (rest_body->rows() != body_.V.rows())
      throw Error(Status::invalid_argument, "the rest body has " + std::to_string(rest_body->rows()) +
                                                " vertices, the body " + std::to_string(body_.V.rows()));
    rest_inside = std::make_unique<InsideTest>(TriMesh{*rest_body, body_.F});
  }
  if (dirty(Step::prepare)) prepare();
  // The body's inside test (with its under layers, or the body at rest) tells the height the
  // garment was made for.
  support();
  embedding_ = gf::find_garment_skeleton(welded_.mesh, garment_bvh_, copy,
                                         rest_inside ? rest_inside.get() : support_inside_.get());
  garment_skeleton_ = embedding_.skeleton;
  garment_skeleton_set_ = true;
  invalidate(Step::deformer);
  return embedding_;
}

const Embedding& Fitter::embed_garment_skeleton(const MatX3& head, const MatX3& tail,
                                                const Vec3& view) {
  require_inputs();
  check_skeleton_shape(head, tail, body_skeleton_.size(), "garment skeleton");
  if (!view.allFinite() || view.norm() < 1e-12)
    throw Error(Status::invalid_argument, "view direction must be a non-zero vector");
  if (dirty(Step::prepare)) prepare();
  Skeleton guess = body_skeleton_;
  guess.head = head;
  guess.tail = tail;
  embedding_ = embed_skeleton(garment_bvh_, guess, body_skeleton_, view.normalized());
  const bool same = garment_skeleton_set_ &&
                    same_joints(garment_skeleton_, embedding_.skeleton.head, embedding_.skeleton.tail);
  garment_skeleton_ = embedding_.skeleton;
  garment_skeleton_set_ = true;
  if (!same) invalidate(Step::deformer);
  return embedding_;
}

void Fitter::set_regions(VecX t) {
  if (t.size() == 0) {
    regions_given_ = false;
    region_t_.resize(0);
  } else {
    if (t.size() != body_.V.rows())
      throw Error(Status::invalid_argument,
                  "regions give " + std::to_string(t.size()) + " values, the body has " +
                      std::to_string(body_.V.rows()) + " vertices");
    if (!t.allFinite() || t.minCoeff() < 0 || t.maxCoeff() > 1)
      throw Error(Status::invalid_argument, "region coefficients must lie in [0, 1]");
    region_t_ = std::move(t);
    regions_given_ = true;
  }
  invalidate(Step::support_regions);
}

void Fitter::set_girths(std::vector<GirthTarget> girths) {
  for (const auto& g : girths)
    if (!g.plane.point.allFinite() || !g.plane.normal.allFinite() || g.plane.normal.norm() < 1e-12)
      throw Error(Status::invalid_argument, "girth plane needs a finite point and a non-zero normal");
  girths_ = std::move(girths);
  // The penetration-free fit without girths stays valid: only the ease pass re-runs.
  invalidate(Step::adjust);
}

void Fitter::set_option(const std::string& name, double value) {
  if (!std::isfinite(value)) throw Error(Status::invalid_argument, "option " + name + " is not finite");
  if (name == "voxel_size_m") {
    if (value != 0 && (value < 1e-3 || value > 1.0))
      throw Error(Status::invalid_argument, "voxel_size_m must be between 0.001 and 1 (or 0: automatic)");
    options_.voxel_size_m = value;
    invalidate(Step::prepare);
  } else if (name == "max_penetration_iterations") {
    options_.max_penetration_iterations = std::clamp(int(value), 0, 100);
    invalidate(Step::plain_adjust);
  } else if (name == "penetration_offset_m") {
    options_.penetration_offset_m = std::clamp(value, 0.0, 0.05);
    invalidate(Step::plain_adjust);
  } else if (name == "cover_depth_m") {
    options_.cover_depth_m = std::clamp(value, 0.0, 0.1);
    invalidate(Step::plain_adjust);
  } else if (name == "rigidity_passes") {
    options_.rigidity_passes = std::clamp(int(value), 0, 50);
    invalidate(Step::align);
  } else if (name == "resolve_self_crossings") {
    options_.resolve_self_crossings = value != 0;
    invalidate(Step::plain_adjust);
  } else if (name == "resolve_edge_contacts") {
    options_.resolve_edge_contacts = value != 0;
    invalidate(Step::plain_adjust);
  } else if (name == "edge_contact_passes" || name == "fit_outer_surface") {
    (name == "fit_outer_surface" ? options_.fit_outer_surface : options_.edge_contact_passes) = value != 0;
    invalidate(Step::plain_adjust);
  } else if (name == "drape" || name == "drape_steps" || name == "drape_time_ms") {
    if (name == "drape") options_.drape = value != 0;
    else if (name == "drape_steps") options_.drape_steps = std::clamp(int(value), 1, 100000);
    else options_.drape_time_ms = std::clamp(value, 1.0, 3.6e6);
    // The fit stays; only the drape re-runs (or the fit comes back when it is switched off).
    invalidate(Step::drape);
  } else if (name == "weld_tolerance_m") {
    options_.weld_tolerance_m = std::clamp(value, 0.0, 0.01);
    invalidate(Step::prepare);
  } else {
    throw Error(Status::invalid_argument, "unknown option '" + name + "'");
  }
}

void Fitter::require_inputs() const {
  if (body_.V.rows() == 0) throw Error(Status::not_ready, "no body was set");
  if (garment_.V.rows() == 0) throw Error(Status::not_ready, "no garment was set");
  if (body_skeleton_.size() == 0) throw Error(Status::not_ready, "no body skeleton was set");
}

namespace {

// The steps each step is built from (Fitter::Step's order; all come before it).
template <class Step>
std::vector<Step> built_from(Step s) {
  switch (s) {
    case Step::support_regions: return {Step::support};
    case Step::deformer: return {Step::prepare};
    case Step::adjuster: return {Step::prepare};
    case Step::align: return {Step::deformer};
    case Step::plain_adjust: return {Step::support, Step::support_regions, Step::align, Step::adjuster};
    case Step::adjust: return {Step::plain_adjust};
    case Step::drape: return {Step::adjust};
    case Step::metrics: return {Step::adjust, Step::drape};
    default: return {};
  }
}

}  // namespace

void Fitter::invalidate(Step from) {
  dirty_[size_t(from)] = true;
  if (from <= Step::drape) live_drape_.reset();   // it starts from the fit and holds the support
  // Steps come after those they are built from: one pass in order spreads the change.
  for (int s = int(from) + 1; s < int(Step::count); ++s)
    for (const Step input : built_from(Step(s)))
      if (dirty(input)) dirty_[size_t(s)] = true;
}

Fitter::Step Fitter::step(Stage s) {
  switch (s) {
    case Stage::prepare: return Step::prepare;
    case Stage::align: return Step::align;
    case Stage::adjust: return Step::adjust;
    case Stage::metrics: return Step::metrics;
  }
  throw Error(Status::invalid_argument, "unknown stage");
}

int Fitter::stages_done() const {
  int done = 0;
  for (const Stage s : {Stage::prepare, Stage::align, Stage::adjust, Stage::metrics}) {
    if (dirty(step(s))) break;
    ++done;
  }
  return done;
}

const MatX3& Fitter::welded_result() const {
  if (!dirty(Step::drape)) return draped_;
  return adjusted_.rows() ? adjusted_ : aligned_;
}

MatX3 Fitter::result() const {
  const MatX3& welded = welded_result();
  return welded.rows() ? unweld(welded_, welded) : MatX3();
}

const VecX& Fitter::region_t() {
  if (region_t_.size() != body_.V.rows()) {
    const auto t0 = Clock::now();
    try {
      // The support's BVH is the body's when there are no under layers.
      const TriangleBvh* bvh = under_.empty() && !dirty(Step::support) ? &support_inside_->bvh() : nullptr;
      region_t_ = combine_regions(default_loading_regions(body_, body_skeleton_, bvh),
                                  int(body_.V.rows()));
    } catch (const Error& e) {
      // A skeleton without recognisable landmarks still fits: penetrations alone constrain.
      region_t_ = VecX::Zero(body_.V.rows());
      warnings_.push_back(std::string("no default loading regions: ") + e.what());
    }
    timings_ms_["regions"] = ms_since(t0);
  }
  return region_t_;
}

const TriMesh& Fitter::support() {
  if (dirty(Step::support)) {
    // The body plus the under layers (§6): one surface the garment must stay outside of.
    const auto t0 = Clock::now();
    int nv = int(body_.V.rows()), nf = int(body_.F.rows());
    for (const auto& u : under_) nv += int(u.V.rows()), nf += int(u.F.rows());
    support_.V.resize(nv, 3);
    support_.F.resize(nf, 3);
    support_.V.topRows(body_.V.rows()) = body_.V;
    support_.F.topRows(body_.F.rows()) = body_.F;
    layer_anchor_.clear();
    int v0 = int(body_.V.rows()), f0 = int(body_.F.rows());
    TriangleBvh body_bvh;
    if (!under_.empty()) body_bvh = TriangleBvh(body_);
    for (const auto& u : under_) {
      support_.V.middleRows(v0, u.V.rows()) = u.V;
      support_.F.middleRows(f0, u.F.rows()) = u.F.array() + v0;
      // A layer vertex takes its loading coefficient from the body point under it.
      for (int i = 0; i < u.V.rows(); ++i) layer_anchor_.push_back(body_bvh.closest(u.V.row(i)));
      v0 += int(u.V.rows());
      f0 += int(u.F.rows());
    }
    // Built once per body and layers: region edits do not touch these.
    support_inside_ = std::make_unique<InsideTest>(support_);
    support_normals_ = vertex_normals(support_.V, support_.F);
    const auto t_outer = Clock::now();
    support_outer_ = body_outer_surface(support_, *support_inside_, support_normals_);
    timings_ms_["body_outer_surface"] = ms_since(t_outer);
    built(Step::support);
    timings_ms_["body_bvh"] = ms_since(t0);   // its inside test and outer surface, once per body and layers
    int buried = 0;
    for (int f = 0; f < body_.F.rows(); ++f) buried += support_inside_->buried(f);
    counts_["body_buried_triangles"] = buried;
    counts_["body_buried_vertices"] = support_outer_.buried_vertices;
  }
  if (dirty(Step::support_regions)) {
    const VecX& t = region_t();
    support_t_.resize(support_.V.rows());
    support_t_.head(body_.V.rows()) = t;
    for (size_t i = 0; i < layer_anchor_.size(); ++i) {
      const ClosestPoint& c = layer_anchor_[i];
      double ti = 0;
      if (c.triangle >= 0)
        for (int k = 0; k < 3; ++k) ti += c.bary[k] * t[body_.F(c.triangle, k)];
      support_t_[body_.V.rows() + Eigen::Index(i)] = ti;
    }
    built(Step::support_regions);
  }
  return support_;
}

void Fitter::prepare() {
  require_inputs();
  auto t0 = Clock::now();
  welded_ = weld_boundaries(garment_, options_.weld_tolerance_m);
  timings_ms_["weld"] = ms_since(t0);

  // Refuse a garment that is nowhere near the body before spending time on it.
  const Eigen::AlignedBox3d gb = bounds(garment_.V), bb = bounds(body_.V);
  const double gap = gb.exteriorDistance(bb);
  if (gap > options_.max_body_distance_m || gb.intersection(bb).isEmpty()) {
    std::ostringstream msg;
    msg << "garment does not overlap the body (their bounding boxes are " << gap
        << " m apart): check units and placement";
    throw Error(Status::no_overlap, msg.str());
  }

  t0 = Clock::now();
  const double voxel = options_.voxel_size_m > 0 ? options_.voxel_size_m
                                                 : default_voxel_size(welded_.mesh);
  volume_ = build_tet_volume(welded_.mesh, voxel);
  timings_ms_["tet_volume"] = ms_since(t0);

  t0 = Clock::now();
  garment_bvh_ = TriangleBvh(welded_.mesh);
  timings_ms_["garment_bvh"] = ms_since(t0);

  counts_["garment_vertices"] = double(garment_.V.rows());
  counts_["garment_faces"] = double(garment_.F.rows());
  counts_["body_vertices"] = double(body_.V.rows());
  counts_["body_faces"] = double(body_.F.rows());
  counts_["seams_welded"] = welded_.seams;
  counts_["voxel_size_mm"] = volume_.voxel_size_m * 1000.0;
  counts_["voxels"] = volume_.valid_voxels;
  counts_["tets"] = double(volume_.T.rows());
  counts_["tet_vertices"] = double(volume_.V.rows());
  // Positions of the garment as it was welded before mean nothing now.
  aligned_.resize(0, 3);
  adjusted_.resize(0, 3);
  built(Step::prepare);
}

void Fitter::align() {
  if (dirty(Step::deformer)) {
    const auto t0 = Clock::now();
    if (!deformer_) deformer_ = std::make_unique<SkeletonDeformer>();
    deformer_->precompute(volume_, garment_skeleton_, mean_edge_length(welded_.mesh));
    built(Step::deformer);
    timings_ms_["align_precompute"] = ms_since(t0);
    counts_["active_bones"] = double(deformer_->active_bones().size());
    counts_["skeleton_constraints"] = deformer_->constraint_count();
  }
  const auto t0 = Clock::now();
  deformer_->set_rigidity_passes(options_.rigidity_passes);
  const MatX3 tet_positions = deformer_->deform(body_skeleton_);
  counts_["align_iterations"] = deformer_->solve_iterations();
  aligned_ = decode_garment(volume_, tet_positions);
  timings_ms_["align_solve"] = ms_since(t0);
  // Inverted tets are what folds a garment at an armpit or crotch: count them.
  counts_["inverted_tets"] = int(inverted_tets(volume_.T, tet_positions).size());
  adjusted_.resize(0, 3);   // an adjustment of the last alignment
  built(Step::align);
}

void Fitter::adjust() {
  const TriMesh& support_mesh = support();
  auto t0 = Clock::now();
  if (dirty(Step::adjuster)) {
    adjuster_ = std::make_unique<LocalAdjuster>();
    adjuster_->precompute(welded_.mesh);
    built(Step::adjuster);
    timings_ms_["adjust_precompute"] = ms_since(t0);
    t0 = Clock::now();
  }
  AdjustOptions opts;
  opts.max_iterations = options_.max_penetration_iterations;
  opts.offset_m = options_.penetration_offset_m;
  opts.cover_depth_m = options_.cover_depth_m;
  opts.resolve_self_crossings = options_.resolve_self_crossings;
  opts.resolve_edge_contacts = options_.resolve_edge_contacts;
  opts.edge_contact_passes = options_.edge_contact_passes;
  const BodyOuterSurface* outer = options_.fit_outer_surface ? &support_outer_ : nullptr;
  if (dirty(Step::plain_adjust)) {
    plain_adjusted_ = adjuster_->adjust(aligned_, support_mesh, *support_inside_, support_normals_,
                                        support_t_, opts, {}, &adjust_report_, outer);
    built(Step::plain_adjust);
    plain_report_ = adjust_report_;
    timings_ms_["adjust"] = ms_since(t0);
    timings_ms_["adjust_match"] = adjust_report_.ms_match;
    timings_ms_["adjust_detect"] = adjust_report_.ms_detect;
    timings_ms_["adjust_solve"] = adjust_report_.ms_solve;
    timings_ms_["adjust_edge"] = adjust_report_.ms_edge;
  }
  MatX3 adjusted = plain_adjusted_;
  adjust_report_ = plain_report_;

  girth_reports_.clear();
  if (!girths_.empty()) {
    // §5.4: girth targets are set on the penetration-free result; the solve then honours
    // them (kGirthLambda) together with the contact constraints.
    t0 = Clock::now();
    const TriMesh current{adjusted, welded_.mesh.F};
    std::vector<SurfaceConstraint> extra;
    for (const auto& g : girths_) {
      GirthReport r;
      const auto section = garment_section(current, g.plane);
      if (section.empty())
        throw Error(Status::no_overlap, "a girth plane misses the garment");
      // The body girth the ease is over: all body parts the garment loop wraps (both thighs
      // inside a skirt), as the constraints measure it.
      r.body_m = body_girth_inside_m(body_, g.plane, section);
      r.before_m = fit_girth_curve(section).length_m;
      r.target_m = girth_target_length_m(current, body_, g);
      auto c = girth_constraints(current, body_, g, kGirthLambda);
      // The target curve, scaled about its centre, cuts into the body where the garment sits
      // closer than elsewhere: those targets go where the penetration fix would put them, so
      // that the two do not fight over the same points.
      for (auto& sc : c) sc.target = outside_support(sc.target, opts.offset_m);
      extra.insert(extra.end(), c.begin(), c.end());
      girth_reports_.push_back(r);
    }
    adjusted = adjuster_->adjust(aligned_, support_mesh, *support_inside_, support_normals_,
                                 support_t_, opts, extra, &adjust_report_, outer);
    const TriMesh after{adjusted, welded_.mesh.F};
    for (size_t i = 0; i < girths_.size(); ++i) {
      const auto section = garment_section(after, girths_[i].plane);
      girth_reports_[i].after_m = section.empty() ? 0.0 : fit_girth_curve(section).length_m;
    }
    timings_ms_["ease"] = ms_since(t0);
    timings_ms_["ease_detect"] = adjust_report_.ms_detect;
    timings_ms_["ease_solve"] = adjust_report_.ms_solve;
    timings_ms_["ease_edge"] = adjust_report_.ms_edge;
  }
  counts_["penetration_iterations"] = adjust_report_.iterations;
  counts_["penetration_factorizations"] = adjust_report_.factorizations;
  counts_["penetration_normal_exits"] = adjust_report_.normal_exits;
  counts_["penetration_converged"] = adjust_report_.converged ? 1 : 0;
  counts_["self_crossings"] = adjust_report_.self_crossings;
  counts_["apart_constraints"] = adjust_report_.apart_constraints;
  counts_["edge_contact"] = options_.resolve_edge_contacts ? 1 : 0;
  counts_["edge_constraints"] = adjust_report_.edge_constraints;
  counts_["edge_crossings_before_settle"] = adjust_report_.edge_crossings_before_settle;
  counts_["edge_crossings_left"] = adjust_report_.edge_crossings_left;
  counts_["edge_settle_rounds"] = adjust_report_.edge_settle_rounds;
  counts_["edge_vertices_settled"] = adjust_report_.edge_vertices_settled;
  counts_["loading_constraints"] = adjust_report_.loading_constraints;
  adjusted_ = adjusted;
  built(Step::adjust);
}

void Fitter::drape() {
  const auto t0 = Clock::now();
  DrapeOptions o;
  o.max_steps = options_.drape_steps;
  o.max_time_ms = options_.drape_time_ms;
  const std::unique_ptr<Drape> d = new_drape(o);
  d->run();
  keep_drape(*d);
  timings_ms_["drape"] = ms_since(t0);
}

SkinWeights Fitter::skin_weights(const SkinWeights& body) {
  require_inputs();
  const MatX3& fitted = welded_result();
  if (fitted.rows() == 0 || fitted.rows() != welded_.mesh.V.rows() ||
      welded_.to_welded.size() != garment_.V.rows())
    throw Error(Status::not_ready, "no fitted result yet (run a stage first)");
  if (body.joint.rows() == body_.V.rows() && body.joint.size() &&
      (body.joint.minCoeff() < 0 || body.joint.maxCoeff() >= body_skeleton_.size()))
    throw Error(Status::invalid_argument, "the body's skin weights name joints its skeleton (" +
                                              std::to_string(body_skeleton_.size()) + " joints) does not have");
  support();
  // The body alone: a garment over an under layer moves with the body under both.
  TriangleBvh body_only;
  if (!under_.empty()) body_only = TriangleBvh(body_);
  const TriangleBvh& bvh = under_.empty() ? support_inside_->bvh() : body_only;
  const SkinWeights w = transfer_skin_weights(TriMesh{fitted, welded_.mesh.F}, body_, bvh, body);
  const int n = int(garment_.V.rows());
  SkinWeights out{MatX4i(n, 4), MatX4(n, 4)};
  for (int i = 0; i < n; ++i) {
    out.joint.row(i) = w.joint.row(welded_.to_welded[i]);
    out.weight.row(i) = w.weight.row(welded_.to_welded[i]);
  }
  return out;
}

Vec3 Fitter::outside_support(const Vec3& p, double offset) const {
  ClosestPoint cp;
  const double sd = support_inside_->signed_distance(p, &cp);
  if (sd >= offset || cp.triangle < 0) return p;
  if (sd < 0) cp = support_inside_->way_out(p, cp);
  Vec3 out = sd < 0 ? Vec3(cp.point - p) : Vec3(p - cp.point);
  if (!(out.norm() > 1e-9))
    out = interpolated_normal(support_.F, support_normals_, cp.triangle, cp.bary);
  return cp.point + offset * out.normalized();
}

const RestGarment& Fitter::designed_garment() const {
  if (!rest_garment_) rest_garment_ = std::make_unique<RestGarment>(rest_garment(garment_));
  return *rest_garment_;
}

void Fitter::measure() {
  support();
  const auto t0 = Clock::now();
  // Measured against what the garment must stay outside of: the body and its under layers.
  const MatX3 fitted = result();
  metrics_ = measure_fit(garment_, fitted, support_, *support_inside_, support_t_, &designed_garment(),
                         &support_outer_);
  // Where the body cuts into itself under the garment (an arm fused into the torso), cloth
  // between the two parts cannot leave both (a sleeve round the arm crosses the torso): say so
  // when the numbers show it, so that the user fixes the pose rather than the garment.
  fit_warnings_.clear();
  if (metrics_.garment_inside_body > kPenetrationNote || metrics_.body_poking_through > kPenetrationNote ||
      metrics_.body_crossing_edges > kCrossingNote) {
    const TriangleBvh fitted_bvh(TriMesh{fitted, garment_.F});
    int cut = 0;
    for (int f = 0; f < body_.F.rows(); ++f) {
      if (!support_inside_->buried(f)) continue;
      const Vec3 c = (body_.V.row(body_.F(f, 0)) + body_.V.row(body_.F(f, 1)) + body_.V.row(body_.F(f, 2))) / 3.0;
      cut += fitted_bvh.closest(c, kCutReach_m).triangle >= 0;
    }
    if (cut >= kCutTriangles)
      fit_warnings_.push_back(
          "the body cuts into itself under the garment (" + std::to_string(cut) +
          " of its triangles lie inside another part of it: an arm posed into the torso, a thigh "
          "into the belly); cloth between the two parts stays inside one of them or crosses it. "
          "Pose them apart for a clean fit");
  }
  timings_ms_["metrics"] = ms_since(t0);
  built(Step::metrics);
}

void Fitter::run(Stage last) {
  require_inputs();
  const auto t0 = Clock::now();
  for (const auto key : {"weld", "tet_volume", "garment_bvh", "align_precompute", "align_solve",
                         "regions", "body_bvh", "body_outer_surface", "adjust_precompute", "adjust",
                         "adjust_match", "adjust_detect", "adjust_solve", "ease", "ease_detect", "ease_solve",
                         "metrics", "drape"})
    timings_ms_.erase(key);
  if (dirty(Step::prepare)) prepare();
  if (last >= Stage::align && dirty(Step::align)) align();
  if (last >= Stage::adjust && dirty(Step::adjust)) adjust();
  if (last >= Stage::adjust && options_.drape && dirty(Step::drape)) drape();
  if (last >= Stage::metrics && dirty(Step::metrics)) measure();
  timings_ms_["total"] = ms_since(t0);
}

GirthCurve Fitter::girth_curve(const Plane& plane, int control_points, double* garment_m,
                               double* body_m) {
  if (dirty(Step::adjust)) run(Stage::adjust);
  // Section the welded garment, as girth_constraints does, so seams do not split the loop.
  const TriMesh current{welded_result(), welded_.mesh.F};
  const auto section = garment_section(current, plane);
  if (section.empty()) throw Error(Status::no_overlap, "the girth plane misses the garment");
  GirthCurve curve = fit_girth_curve(section, control_points);
  if (garment_m) *garment_m = curve.length_m;
  if (body_m) *body_m = body_girth_inside_m(body_, plane, section);
  return curve;
}

std::string Fitter::measure_json(const MatX3& positions) {
  require_inputs();
  if (positions.rows() != garment_.V.rows())
    throw Error(Status::invalid_argument, "the positions to measure have " +
                                              std::to_string(positions.rows()) + " vertices, the garment " +
                                              std::to_string(garment_.V.rows()));
  if (!positions.allFinite())
    throw Error(Status::invalid_argument, "the positions to measure are not finite");
  support();
  return metrics_json(measure_fit(garment_, positions, support_, *support_inside_, support_t_, &designed_garment(),
                                  &support_outer_));
}

std::string Fitter::report_json() const {
  FitReportParts parts;
  parts.timings_ms = &timings_ms_;
  parts.counts = &counts_;
  const bool measured = !dirty(Step::metrics);
  if (measured) parts.metrics = &metrics_;
  if (!dirty(Step::drape)) {
    parts.drape = &drape_report_;
    parts.drape_metrics_before = &drape_metrics_before_;
    parts.drape_step_cap = options_.drape_steps;
    parts.drape_time_cap_ms = options_.drape_time_ms;
  }
  if (!embedding_.confidence.empty()) parts.garment_skeleton_confidence = &embedding_.confidence;
  if (!girth_reports_.empty()) parts.girths = &girth_reports_;
  parts.warnings = warnings_;
  if (measured) parts.warnings.insert(parts.warnings.end(), fit_warnings_.begin(), fit_warnings_.end());
  parts.stages_done = stages_done();
  return gf::report_json(parts);
}

}  // namespace gf
