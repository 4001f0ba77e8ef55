// Local adjustment of the garment surface (paper §5.1-5.3): cotangent Laplacian deformation
// with T_i = I, constrained by matching pairs in loading regions and by penetration fixes in
// both directions, iterated until nothing penetrates. Keeps the symbolic factorization.
#pragma once
#include <Eigen/SparseCholesky>
#include "bvh.h"
#include "laplacian.h"
#include "matching.h"

namespace gf {

// A soft position constraint on a point of G given by barycentric weights on up to 3 vertices
// (a vertex: one weight 1; a point on an edge or triangle: 2 or 3 weights).
struct SurfaceConstraint {
  Eigen::Vector3i vertex;   // unused slots: -1
  Vec3 weight;
  Vec3 target;
  double lambda;
};

struct AdjustOptions {
  int max_iterations = 8;          // penetration iterations (reported when hit)
  double offset_m = 0.002;         // how far outside the body penetrating vertices are put
  double search_radius_m = 0.05;
  double cover_distance_m = 0.05;  // a body vertex this near G (off its boundary) is covered
  double penetration_weight = 2.0; // first lambda of a penetration constraint (doubles while
                                   // the penetration persists)
};

struct AdjustReport {
  int iterations = 0;
  bool converged = false;          // no garment vertex inside, no covered body vertex outside
  int garment_inside = 0;          // at the end
  int body_outside = 0;
  int loading_constraints = 0;
  int penetration_constraints = 0; // garment vertices pulled out of the body (all iterations)
  int cover_constraints = 0;       // body vertices that pulled G over them (all iterations)
  int garment_inside_start = 0;    // before the first solve
  int body_outside_start = 0;
};

class LocalAdjuster {
 public:
  // @param[in] rest    G as given (its cotangent Laplacian coordinates are kept: detail)
  void precompute(const TriMesh& rest);
  // Runs matching + penetration iterations from `start` (the aligned garment). `extra` adds
  // constraints (girth targets, §5.4) kept through all iterations.
  MatX3 adjust(const MatX3& start, const TriMesh& body, const InsideTest& body_inside,
               const MatX3& body_normals, const VecX& region_t, const AdjustOptions& options,
               const std::vector<SurfaceConstraint>& extra, AdjustReport* report);

  int vertex_count() const { return n_; }

 private:
  // Index into K_'s value array of entry (row, col); the pattern holds every vertex pair that
  // shares a face (so any surface constraint fits without changing the symbolic factorization).
  int entry(int row, int col) const;
  void add_constraint_terms(const SurfaceConstraint& c);

  int n_ = 0;
  MatX3i F_;
  SparseMat L_;                 // row-normalised cotangent Laplacian of the rest garment (Eq. 3)
  SparseMat K0_;                // L^T L + eps I, with the face pairs' pattern
  SparseMat K_;                 // K0_ plus this iteration's A^T Lambda A (same pattern)
  Eigen::SimplicialLDLT<SparseMat> solver_;
  std::vector<char> boundary_;  // vertices on an open boundary of G
  std::vector<int> patch_;      // consistently oriented patch of each face (pieces of G split
  int patches_ = 0;             // where neighbouring faces disagree on their winding)
  bool ready_ = false;
};

}  // namespace gf
