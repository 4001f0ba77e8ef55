// Local adjustment of the garment surface (paper §5.1-5.3): cotangent Laplacian deformation
// with T_i = I, constrained by matching pairs in loading regions and by penetration fixes in
// both directions, iterated until nothing penetrates. Keeps the symbolic factorization.
//
// Energy (Eq. 4 on the surface):
//   beta ||L x - L start||^2 + mu ||x - start||^2 + sum_c lambda_c ||sum_k w_ck x_k - b_c||^2
// L: row-normalised cotangent Laplacian with the weights of the rest garment (precompute).
// Its coordinates delta = L start are taken from the aligned garment `start`, not the rest
// one: Laplacian coordinates are not rotation invariant, and the aligned garment already
// carries the body's pose (§5: the local rotations left are small, T_i = I); its wrinkles,
// ruffles and ease are the detail kept. mu is a weak anchor to `start` so that a fix fades
// out over some ten edge lengths instead of sliding all of G (it never pulls G to the body).
// Constraints: loading pairs (§5.2, Eq. 8 weights) pull G onto the body along the body normal;
// garment vertices inside the body go to their closest body point plus the offset, a
// penetrating patch moving out as a whole (§5.3, case 1); covered body vertices outside G pull
// their closest point on G (barycentric, Eq. 1) over them (§5.3, case 2). Penetration
// constraints accumulate over iterations (weights grow while a penetration persists), so the
// iteration converges instead of oscillating.
#pragma once
#include <Eigen/SparseCholesky>
#include <memory>
#include "body_outer_surface.h"
#include "inside_test.h"
#include "laplacian.h"
#include "low_rank_update.h"
#include "matching.h"
#include "surface_constraint.h"

namespace gf {

struct AdjustCall;
struct AdjustState;
struct EdgeContact;
struct InsideHit;
struct LapTimer;

struct AdjustOptions {
  int max_iterations = 16;         // penetration iterations (reported when hit)
  int fold_free_after = 8;         // passes after this many go on only while they flip no
                                   // more faces (against G as given) than it did
  // A pass that changes constraints on at most this many new points of G solves with the
  // factors it has instead of factorizing again (same result). Each costs a sparse solve, about
  // a hundredth of a factorization on the demo dress (3.5k vertices: 0.1 vs 14 ms), less for
  // larger garments (a factorization grows faster than a path of its elimination tree): 96 and
  // 384 time the same on the demo, 192 fits the 8.4k-vertex onepiece 12 % faster than 96.
  // 0: always factorize.
  int max_new_update_terms = 192;
  bool resolve_self_crossings = true;   // undo crossings of G through itself the fit makes
  // Move G out where it crosses the body between vertices (edge_contact.h). Off here, on in
  // every one-fit path (web/src/lib/fit_meshes.ts ONE_FIT_CORE_OPTIONS): it takes most fits to
  // 0 cloth edges through the body; a pass tests again only the edges and faces of G that moved
  // farther than their clearance, but edits still take 1-1.4x as long (more passes) and a warm
  // start ends farther from a fit from scratch (mm, up to 16 on the shared t-shirt).
  bool resolve_edge_contacts = false;
  bool edge_contact_passes = true;      // ... as constraints in the passes too, not only by the
                                        // final step (off: faster edits, but a warm start may
                                        // then settle differently from a cold one)
  double offset_m = 0.002;         // how far outside the body penetrating vertices are put
  double search_radius_m = 0.05;
  double cover_distance_m = 0.05;  // a body vertex this near G (off its boundary) is covered
  double cover_depth_m = 0.015;    // ... and pulls G over it when at most this far outside: a
                                   // hand beyond a cuff or a neck above a collar is farther
  double penetration_weight = 6.0; // first lambda of a penetration constraint (x4 while the
                                   // penetration persists)
  double loading_weight = 2.0;     // scale of Eq. 8's lambda (at most e) for loading pairs
  double contact_full_m = 0.01;    // loading pairs up to this far pull with their full weight,
  double contact_none_m = 0.03;    // fading to none at this distance: the ease of a loose
                                   // garment (a jacket 3 cm off the chest) is kept
  double laplacian_weight = 1000;   // weight of the detail term ||L x - delta||^2 against the
                                   // constraints (Eq. 8's lambda <= e): each fix spreads
                                   // smoothly over its neighbourhood instead of denting G
  double anchor_weight = 0.1;      // every vertex weakly kept where alignment put it, so that a
                                   // fix fades over ~(laplacian_weight / anchor_weight)^(1/4)
                                   // = 10 edge lengths instead of moving all of G (it never
                                   // pulls G towards the body)
};

struct AdjustReport {
  int iterations = 0;
  int factorizations = 0;          // of those, the ones whose system changed
  bool converged = false;          // no garment vertex inside, no covered body vertex outside
  int garment_inside = 0;          // at the end
  int body_outside = 0;
  int loading_constraints = 0;
  int penetration_constraints = 0; // garment vertices pulled out of the body (all iterations)
  int cover_constraints = 0;       // body vertices that pulled G over them (all iterations)
  int normal_exits = 0;            // penetrations sent out along G's normal, not to the
                                   // closest body point (all iterations)
  int self_crossings = 0;          // edges of G through its triangles, at the end (those G has
                                   // as given not counted)
  int apart_constraints = 0;       // points of G moved off another layer of G (all iterations)
  int edge_constraints = 0;        // edge contacts constrained (edge_contact.h, all iterations)
  int edge_crossings_before_settle = 0;   // edges of G through the body and of the body
  int edge_crossings_left = 0;            // through G, after the last solve and at the end
  int edge_settle_rounds = 0;      // rounds of the final step that moved G
  int edge_vertices_settled = 0;   // vertex moves the final step made (all rounds)
  int self_crossings_start = 0;
  int garment_inside_start = 0;    // before the first solve
  int body_outside_start = 0;
  double ms_match = 0;             // smoothed normals, matching pairs, loading constraints
  double ms_detect = 0;            // penetration tests, both directions, all iterations
  double ms_solve = 0;             // assembly, numeric factorization and solves
  double ms_edge = 0;              // of ms_detect: the edge contact tests and the final step
  bool warm_start = false;         // started from the last call's state (same start and body)
};

class LocalAdjuster {
 public:
  LocalAdjuster();
  ~LocalAdjuster();
  // @param[in] rest    G as given (its cotangent Laplacian coordinates are kept: detail)
  void precompute(const TriMesh& rest);
  // Runs matching + penetration iterations from `start` (the aligned garment). A call with the
  // same start, body (same vertex storage) and options as the last one (an edit of region_t or
  // of `extra`) reuses its matching pairs and penetration tests of the start, starts from
  // the penetration constraints it ended with, and tests again only the body near where G
  // moves from its last result: it converges in a pass or two. `extra` adds
  // constraints (girth targets, §5.4) kept through all iterations; their lambda is in the
  // paper's units (Eq. 4 with a unit detail term: 5 is hard-ish) and is scaled by
  // options.laplacian_weight here. region_t may be empty (no loading regions).
  // \note Throws not_ready before precompute, invalid_argument for mismatched sizes, NaN or
  //       a constraint whose vertices share no face of G, solver_failed if a solve fails.
  // `outer` (may be null: every part of the body exposed): the body's outer surface
  // (body_outer_surface.h); buried skin is not covered and buried triangles are not crossed.
  MatX3 adjust(const MatX3& start, const TriMesh& body, const InsideTest& body_inside,
               const MatX3& body_normals, const VecX& region_t, const AdjustOptions& options,
               const std::vector<SurfaceConstraint>& extra, AdjustReport* report,
               const BodyOuterSurface* outer = nullptr);

  int vertex_count() const { return n_; }

 private:
  // Index into K_'s value array of entry (row, col); the pattern holds every vertex pair that
  // shares a face (so any surface constraint fits without changing the symbolic factorization).
  int entry(int row, int col) const;
  void add_constraint_terms(const SurfaceConstraint& c);

  // The steps of adjust() over the call's inputs and its one state (adjust_state.h): the tests
  // of the start (local_adjust.cpp), the tests of each pass and the penetration constraints
  // they give (penetration.cpp), and the solve (local_adjust.cpp).
  void test_start(const AdjustCall& call, AdjustState& s, const VecX& region_t, LapTimer& timer);
  std::vector<double> outward_sides(const AdjustCall& call, const AdjustState& s) const;
  std::vector<SurfaceConstraint> fixed_constraints(const AdjustCall& call, const AdjustState& s,
                                                   const std::vector<SurfaceConstraint>& extra) const;
  void detect_inside(const AdjustCall& call, AdjustState& s, const MatX3& X, bool first) const;
  void aim_along_garment(const AdjustCall& call, AdjustState& s, const MatX3& X) const;
  void detect_outside(const AdjustCall& call, AdjustState& s, const MatX3& X, bool refit, bool moved,
                      bool exact) const;
  void detect_crossings(const AdjustCall& call, AdjustState& s) const;
  std::vector<double> patch_shift(AdjustState& s, const std::vector<InsideHit>& hits, const MatX3& X) const;
  void add_penetration_constraints(const AdjustCall& call, AdjustState& s, const MatX3& X) const;
  // Edge contacts (edge_contact.cpp): the edges to test, the tests of a pass, their
  // constraints, and the final step that moves out what still crosses.
  void near_body(const AdjustState& s, const MatX3& X, std::vector<char>& edges, std::vector<char>& faces) const;
  void skip_apart(AdjustState& s, const MatX3& X, std::vector<char>& edges, std::vector<char>& faces) const;
  int edges_through_body(const AdjustCall& call, AdjustState& s, const MatX3& X, const std::vector<char>& edges,
                         const std::vector<char>& faces, std::vector<EdgeContact>& out, int* body_edges,
                         bool keep_clearance = true) const;
  void prepare_edge_lists(const AdjustCall& call, AdjustState& s) const;
  void detect_edge_contacts(const AdjustCall& call, AdjustState& s, const MatX3& X, bool keep_clearance = true) const;
  void add_edge_constraints(const AdjustCall& call, AdjustState& s) const;
  MatX3 settle_edge_contacts(const AdjustCall& call, AdjustState& s, MatX3 X) const;
  bool settle_move(const AdjustCall& call, const AdjustState& s, const EdgeContact& c, MatX3& X,
                   std::vector<char>& moved) const;
  MatX3 solve(const AdjustCall& call, const AdjustState& s, const std::vector<SurfaceConstraint>& fixed);
  static double candidate_reach(const AdjustOptions& options);   // of a body vertex's cover test

  int n_ = 0;
  MatX3i F_;
  SparseMat L_;                 // row-normalised cotangent Laplacian of the rest garment (Eq. 3)
  SparseMat K0_;                // L^T L, with the face pairs' pattern (explicit zeros)
  SparseMat K_;                 // K0_ plus this iteration's A^T Lambda A (same pattern)
  std::vector<int> diagonal_;   // index of entry (i, i) in K_'s values
  Eigen::SimplicialLDLT<SparseMat> solver_;
  // What solver_'s factors hold (kept across calls: an edit's first pass starts from them),
  // and the solver for those factors plus the constraints changed since.
  struct Factored {
    bool valid = false;
    double beta = 0, anchor = 0;
    std::vector<RankOneTerm> weights;   // constraint_weights() at the factorization
  } factored_;
  RankOneUpdatedSolver updated_solver_;
  CurvatureFlow flow_;          // smoothing for the matching normals, on the rest garment
  std::vector<char> boundary_;  // vertices on an open boundary of G
  std::vector<int> adjacency_start_, adjacency_;   // vertex neighbours (CSR)
  MatX3 rest_V_;                // G as given, for the fold test
  std::vector<char> designed_crossing_;   // vertices where G as given passes through itself
  std::vector<int> patch_;      // consistently oriented patch of each face (pieces of G split
  int patches_ = 0;             // where neighbouring faces disagree on their winding)
  bool ready_ = false;
  std::unique_ptr<AdjustState> warm_;   // the last call's state: the next one's warm start
};

}  // namespace gf
