// Physically based draping after the fit (paper §6: the optional post-process; the paper uses
// Baraff–Witkin). Projective dynamics (Bouaziz et al. 2014): implicit Euler whose every step is
// a few local/global iterations over one prefactorized sparse LDLT (the system matrix depends
// only on the rest shape, the masses and the time step). Energies: stretch and shear of each
// triangle against its rest shape (the garment as designed), bending (mean-curvature vector
// keeps its rest length and side), soft pins (the loading regions carry the garment),
// gravity (-Y).
// Contact with an obstacle (the body and its under layers) with Coulomb friction, after each
// step, such that no cloth vertex or edge ever ends a step inside or across the obstacle:
//   - each vertex's motion in a step is bounded (max_step_motion_m, below half the thinnest
//     part of the obstacle it must see: a finger), and its path is ray-tested against the
//     obstacle (continuous for vertices);
//   - every edge whose end moved is tested exactly against the obstacle's triangles at the
//     end of the step; an edge that did not cross before the step and crosses after it has
//     its two ends taken back to where they were (repeated until none is left: the state
//     before the step had no such edge, so this ends), and likewise for new crossings of an
//     edge through the cloth's own triangles;
//   - edges that cross at the start (the fit leaves a few) are pushed out through the
//     obstacle's surface at their deepest point until they no longer cross.
// Units: metres, seconds, kilograms; +Y up.
#pragma once
#include <Eigen/Sparse>
#include <Eigen/SparseCholesky>
#include <set>
#include <vector>

#include "inside_test.h"
#include "types.h"

namespace gf {

struct DrapeOptions {
  // 1/30 s: at 1/20 or 1/25 s the bench's 4.4k garment rests in fewer steps (91, 120 against 128)
  // but the square cloth dropped on a sphere slides to one side (corners 50-60 mm apart, not 20).
  double time_step_s = 1.0 / 30.0;
  int iterations = 4;                  // local/global iterations per step
  int max_steps = 300;                 // step cap
  double max_time_ms = 10000;          // time cap (wall clock)
  double density_kg_m2 = 0.2;          // cloth area density (cotton: 0.1-0.3)
  double stretch_stiffness = 2000;     // N/m, per unit rest area in the PD weight
  double bend_stiffness = 2e-5;        // N m
  double pin_stiffness = 50;           // N/m per unit pin weight, times the vertex's area / mean area
  double gravity_m_s2 = 9.81;
  double damping = 0.05;               // share of the velocity removed per step (air, internal)
  // While the cloth only creeps after the fall (kinetic energy below half its peak, no vertex
  // faster than 5 rest speeds: free folds drifting, contact and guards against the solve), the
  // damping grows by this much per step, up to max_damping; it falls back as soon as the cloth
  // moves faster again. 0: constant damping.
  double damping_growth = 0.05;
  double max_damping = 0.6;
  double friction = 0.4;               // Coulomb coefficient against the obstacle
  double thickness_m = 0.002;          // the cloth keeps this far off the obstacle
  double max_step_motion_m = 0.004;    // per vertex and step (the guard against tunnelling)
  double rest_speed_m_s = 0.01;        // at rest: max vertex speed below this ...
  double rest_kinetic_j = 1e-6;        // ... and kinetic energy below this
  int rest_steps = 3;                  // ... for this many steps in a row
  bool self_crossing_guard = true;     // take back moves that make new cloth-cloth crossings
  // Bending stays out of the system matrix (lagged on the right-hand side, same fixed point)
  // while its diagonal is at most this share of the rest of the matrix's; 0: always in it.
  double bending_out_of_matrix_ratio = 0.05;
};

struct DrapeReport {
  int steps = 0;
  double ms = 0;
  double max_step_ms = 0;
  double precompute_ms = 0;
  double residual_speed_m_s = 0;       // largest vertex speed at the last step
  double residual_motion_m = 0;        // largest vertex motion in the last step
  double kinetic_energy_j = 0;
  bool at_rest = false;
  int body_crossing_edges_before = 0, body_crossing_edges_after = 0;
  int self_crossing_edges_before = 0, self_crossing_edges_after = 0;   // new against the rest
  int vertices_inside_before = 0, vertices_inside_after = 0;
  int moves_taken_back = 0;            // vertex moves undone by the crossing guards, all steps
  int moves_taken_back_self = 0;       // ... of which by the self-crossing guard
  // Where the steps' time went (ms, all steps): the local/global solve, the contact with the
  // obstacle, the body-crossing edge tests, the cloth self-crossing guard.
  double solve_ms = 0, contact_ms = 0, body_guard_ms = 0, self_guard_ms = 0;
  long factor_nonzeros = 0;            // in L of the system matrix's LDLT
  bool bending_in_matrix = false;
  double max_motion_m = 0;             // largest vertex motion in any step
};

class Drape {
 public:
  // @param[in] rest    the garment as designed: rest shape of stretch and bending, #V by 3, F
  // @param[in] pin_weight  #V (or empty): 0..1 per vertex, how strongly it is held at its pin
  //                        target (the loading regions)
  // @param[in] obstacle    what the cloth must stay outside of (may be null); kept by pointer
  void precompute(const TriMesh& rest, const VecX& pin_weight, const InsideTest* obstacle,
                  const DrapeOptions& options);
  // Starts from positions x0 (#V by 3, same vertices as rest) with velocity v0 (empty: 0).
  // Pin targets are the positions given here unless set_pin_targets() is called after.
  void start(const MatX3& x0, const MatX3& v0 = MatX3());
  void set_pin_targets(const MatX3& targets) { pin_target_ = targets; }
  // One time step; returns true once at rest (see DrapeOptions).
  bool step();
  // Steps until at rest, the step cap or the time cap, then finish().
  const DrapeReport& run();
  // At rest, or the step or the time cap reached.
  bool done() const {
    return report_.at_rest || report_.steps >= opt_.max_steps || report_.ms >= opt_.max_time_ms;
  }
  // Counts what crosses the obstacle or the cloth and what lies inside, at the current
  // positions (the report's *_after); for a drape stepped from outside.
  void finish();

  const MatX3& positions() const { return x_; }
  const MatX3& velocities() const { return v_; }
  const DrapeReport& report() const { return report_; }
  // Kinetic + gravitational + elastic energy of the current state (J), for tests.
  double energy() const;
  // Edges of the cloth crossing a triangle of the obstacle at positions X (exact test).
  int body_crossing_edges(const MatX3& X) const;
  // Cloth edges crossing a cloth triangle (sharing no vertex) at X that the rest shape has not.
  int new_self_crossing_edges(const MatX3& X) const;

 private:
  void start_cloth();
  void local_global(const MatX3& y, MatX3& x);
  VecX motion_allowance(const MatX3& prev) const;
  void contact(const MatX3& prev, MatX3& x);
  bool edge_crosses_obstacle(const Vec3& a, const Vec3& b) const;
  void push_out_crossing_edges(MatX3& x);
  int guard_crossings(const MatX3& prev, MatX3& x);

  DrapeOptions opt_;
  const InsideTest* obstacle_ = nullptr;
  MatX3 rest_;
  MatX3i F_;
  std::vector<Eigen::Vector2i> edges_;
  std::vector<std::vector<int>> vertex_edges_;
  VecX mass_, pin_w_;
  MatX3 pin_target_;
  // Stretch: per triangle, the 2x3 operator from its vertex positions to F^T, and its weight.
  std::vector<Eigen::Matrix<double, 2, 3>> grad_;
  VecX tri_w_;
  // Bending: C (cotangent, rest), rest |C X0| per vertex, weights.
  Eigen::SparseMatrix<double> cot_;
  VecX bend_rest_, bend_w_;
  VecX bend_side_;   // per vertex: the side of its rest curvature along its normal (+-1, 0 flat)
  bool bending_ = true;
  bool bending_in_matrix_ = false;   // else lagged on the right-hand side
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>> solver_;
  std::vector<std::pair<int, int>> rest_self_;   // (edge, triangle) crossings of the rest shape
  std::vector<char> edge_crossing_;              // per edge: crosses the obstacle now
  TriangleBvh cloth_;                            // over x_ (refitted each step)
  std::set<std::pair<int, int>> self_now_;       // (edge a * #V + b, triangle) crossing at x_
  MatX3 x_, v_;
  // Per vertex, a lower bound on its distance to the obstacle (the distance when last queried,
  // less every move since): vertices and edges far from it skip the contact and crossing tests.
  VecX clearance_;
  int calm_steps_ = 0;
  double damping_now_ = 0;      // the damping of the next step (adaptive: see damping_growth)
  double peak_kinetic_j_ = 0;
  DrapeReport report_;
};

}  // namespace gf
