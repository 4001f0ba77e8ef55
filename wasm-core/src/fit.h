// The whole fit as a stateful session: inputs are set once, stages run in order and are
// cached, and an edit (a garment skeleton, regions, girths) re-runs only what depends on it.
// Stages: prepare (weld, tet volume, BVHs) -> align (§4) -> adjust (§5) -> metrics.
#pragma once
#include <bitset>
#include <chrono>
#include <map>
#include <memory>
#include "drape.h"
#include "girth.h"
#include "inside_test.h"
#include "local_adjust.h"
#include "metrics.h"
#include "report.h"
#include "skeleton_deform.h"
#include "skeleton_embed.h"
#include "skin_transfer.h"
#include "tet_volume.h"
#include "weld.h"

namespace gf {

// The stages a caller runs, by number across the C API (gf_run) and in the report
// ("stages_done"); web/src/core/core.ts's STAGES lists them in this order (npm run check:core).
enum class Stage : int { prepare = 0, align = 1, adjust = 2, metrics = 3 };

struct FitOptions {
  double voxel_size_m = 0;          // 0: default_voxel_size(garment)
  int max_penetration_iterations = 16;
  double penetration_offset_m = 0.002;
  double weld_tolerance_m = 1e-5;
  double cover_depth_m = AdjustOptions().cover_depth_m;  // see local_adjust.h
  double max_body_distance_m = 1.0;  // a garment farther than this from the body is refused
  int rigidity_passes = 4;            // as-rigid-as-possible passes of the alignment (0: the
                                      // paper's linear solve alone)
  bool resolve_self_crossings = AdjustOptions().resolve_self_crossings;
  bool resolve_edge_contacts = AdjustOptions().resolve_edge_contacts;
  bool edge_contact_passes = AdjustOptions().edge_contact_passes;
  // Fit against the body's outer surface (body_outer_surface.h); off: against all of it.
  bool fit_outer_surface = true;
  // Physically based drape after the fit (drape.h): off by default; step and time caps.
  bool drape = false;
  int drape_steps = DrapeOptions().max_steps;
  double drape_time_ms = DrapeOptions().max_time_ms;
};

class Fitter {
 public:
  void set_body(TriMesh body);
  void set_body_skeleton(Skeleton skeleton);
  void add_under_layer(TriMesh layer);   // a fitted garment that is part of the body (§6)
  void clear_under_layers();
  void set_garment(TriMesh garment);
  // Garment skeleton S_G: same joints and parents as the body's. Unset: a copy of S_H.
  void set_garment_skeleton(const MatX3& head, const MatX3& tail);
  // Automatic S_G (skeleton_embed.h); returns the embedding. `rest_head`/`rest_tail` (optional):
  // the body skeleton in its rest pose, the copy to fit into a garment made in that pose when
  // the body is posed; `rest_body` (optional): the body's vertices in that pose (a rigged
  // body's bind pose), against which the height the garment was made for is judged (a squat
  // is shorter than the body standing).
  const Embedding& auto_garment_skeleton(const MatX3* rest_head = nullptr,
                                         const MatX3* rest_tail = nullptr,
                                         const MatX3* rest_body = nullptr);
  // Embeds a dragged skeleton along view_dir (§4.1) and makes it S_G.
  const Embedding& embed_garment_skeleton(const MatX3& head, const MatX3& tail, const Vec3& view);
  // Per body vertex loading coefficient; empty: default regions from the skeleton.
  void set_regions(VecX t);
  void set_girths(std::vector<GirthTarget> girths);
  FitOptions& options() { return options_; }
  void set_option(const std::string& name, double value);

  // Runs every stage up to and including `last` that is not already up to date.
  void run(Stage last);

  // Garment positions in the input's vertex order: of the drape, else the adjustment, else the
  // alignment, whichever ran last (empty before the first alignment).
  MatX3 result() const;
  const Skeleton& garment_skeleton() const { return garment_skeleton_; }
  const std::vector<bool>& constrained_joints() const { return embedding_.constrained; }
  // Per joint, 0..1, of the automatic skeleton (garment_skeleton.h); empty otherwise.
  const std::vector<double>& joint_confidence() const { return embedding_.confidence; }
  const VecX& region_t();
  int garment_vertex_count() const { return int(garment_.V.rows()); }
  int body_vertex_count() const { return int(body_.V.rows()); }
  // Girth curve of the current result in a plane (for the editor): the fitted curve plus
  // the garment and body girth lengths.
  GirthCurve girth_curve(const Plane& plane, int control_points, double* garment_m, double* body_m);
  // Skin weights of the current result (input vertex order) from the body's, one row per body
  // vertex: the fitted garment then animates with the body's rig (skin_transfer.h).
  SkinWeights skin_weights(const SkinWeights& body);
  std::string report_json() const;

  // The drape stepped from outside, for the app's live drape (fit_drape.cpp): drape_start()
  // begins from the fit (fitting first if needed) with the session's step and time caps;
  // drape_step() runs up to `steps` steps or `max_ms`, and its report says whether the drape
  // is done (at rest or a cap); drape_finish() makes its positions the result (the report's
  // drape section; the metrics re-run when next asked); drape_discard() brings the fit back.
  void drape_start();
  const DrapeReport& drape_step(int steps, double max_ms);
  bool drape_done() const;
  MatX3 drape_positions() const;   // input vertex order
  void drape_finish();
  void drape_discard();
  // The metrics (docs/metrics.md) of any positions of the garment (input vertex order) on the body and
  // its under layers: the garment as designed, another tool's fit. JSON like the report's.
  std::string measure_json(const MatX3& positions);

 private:
  // What the session caches, in the order it is built. Each step is dirty until built and
  // becomes dirty again when an input changes or a step it is built from does (built_from() in
  // fit.cpp); the four Stages are steps, the others parts of them that outlive some edits.
  enum class Step : int {
    support,          // the body plus under layers: mesh, inside test, normals
    support_regions,  // their loading coefficients
    prepare,          // weld, tet volume, garment BVH
    deformer,         // the alignment's factorization (prepare + garment skeleton)
    adjuster,         // the adjustment's factorization (prepare)
    align,
    plain_adjust,     // adjusted without girth targets: survives a girth edit
    adjust,
    drape,
    metrics,
    count
  };
  static Step step(Stage s);
  bool dirty(Step s) const { return dirty_[size_t(s)]; }
  void built(Step s) { dirty_[size_t(s)] = false; }
  int stages_done() const;
  const MatX3& welded_result() const;   // result() before unwelding

  void require_inputs() const;
  void invalidate(Step from);   // from and every step built from it
  void prepare();
  void align();
  void adjust();
  void measure();
  void drape();   // the fitted garment settles under gravity on the support (after adjust)
  // A drape of the fit with the loading regions as pins, started (fit_drape.cpp).
  std::unique_ptr<Drape> new_drape(const DrapeOptions& o);
  void keep_drape(const Drape& d);   // its positions and report become the session's drape
  Drape& live_drape() const;
  const TriMesh& support() ;   // the body plus under layers: what the garment must not enter
  // p, or the nearest point `offset` outside the support where p is inside or closer than that.
  Vec3 outside_support(const Vec3& p, double offset) const;

  TriMesh body_, garment_;
  Skeleton body_skeleton_, garment_skeleton_;
  bool garment_skeleton_set_ = false;
  std::vector<TriMesh> under_;
  VecX region_t_;
  bool regions_given_ = false;
  std::vector<GirthTarget> girths_;
  std::vector<GirthReport> girth_reports_;
  FitOptions options_;

  std::bitset<size_t(Step::count)> dirty_ = std::bitset<size_t(Step::count)>().set();
  Welded welded_;
  TetVolume volume_;
  TriangleBvh garment_bvh_;
  std::unique_ptr<SkeletonDeformer> deformer_;
  std::unique_ptr<LocalAdjuster> adjuster_;
  TriMesh support_;
  std::vector<ClosestPoint> layer_anchor_;  // body point under each layer vertex
  std::unique_ptr<InsideTest> support_inside_;
  BodyOuterSurface support_outer_;   // what of the support no other part of it buries
  MatX3 support_normals_;
  VecX support_t_;
  Embedding embedding_;
  // Positions of the welded garment after each stage (empty once an earlier stage re-ran).
  MatX3 aligned_, adjusted_, draped_;
  MatX3 plain_adjusted_;               // adjusted without girth targets (welded order)
  AdjustReport plain_report_;
  AdjustReport adjust_report_;
  FitMetrics metrics_;
  // The garment as designed, for the metrics of every fit of it (built at the first).
  mutable std::unique_ptr<RestGarment> rest_garment_;
  const RestGarment& designed_garment() const;
  DrapeReport drape_report_;
  std::unique_ptr<Drape> live_drape_;   // the drape being stepped from outside, if any
  FitMetrics drape_metrics_before_;
  std::map<std::string, double> timings_ms_;
  std::map<std::string, double> counts_;
  std::vector<std::string> warnings_;        // about the inputs (kept until the body changes)
  std::vector<std::string> fit_warnings_;    // about the last measured fit
};

}  // namespace gf
