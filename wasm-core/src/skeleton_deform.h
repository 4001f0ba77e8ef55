// Skeleton-driven volumetric deformation (paper §4.2, Eqs. 3-5): bisecting-plane segmentation
// of the tet volume into bones, bone samples mapped by length mapping, per-vertex rotations
// slerped along each bone, and a sparse least-squares solve on the uniform graph Laplacian.
#pragma once
#include <Eigen/SparseCholesky>
#include <algorithm>
#include <memory>
#include "laplacian.h"
#include "tet_volume.h"

namespace gf {

// Rotation (and axial stretch) along every bone for one body skeleton S_H (§4.2): Q_i at the
// bone's midpoint (shortest arc from the S_G bone to the S_H bone, twisted as S_H's rig turned
// the bone when S_H carries rotations: joint positions cannot tell twist), the mean of the
// adjacent active bones at each joint, slerped in between.
// Inactive bones carry the identity.
struct BoneRotations {
  std::vector<Quat> head, mid, tail;               // per bone
  std::vector<double> head_scale, mid_scale, tail_scale;  // |B^H| / |B^G|, same layout
  // At fraction s in [0,1] along the bone: head -> mid on [0, 0.5], mid -> tail on [0.5, 1].
  Quat rotation(int bone, double s) const;
  double scale(int bone, double s) const;
};

// Which least-squares energy the solve minimises (both linear; see skeleton_deform.cpp).
enum class AlignEnergy {
  rotated_edges,          // sum over tet edges |(v'_i - v'_j) - T_ij (v_i - v_j)|^2 (default)
  laplacian_coordinates,  // Eq. 4 literally: sum_i |L(v'_i) - T_i d_i|^2, normal eqs. of L^T L
};

class SkeletonDeformer {
 public:
  // Segments the volume by the garment skeleton S_G, places constraints (joints and bone
  // samples every sample_spacing_m that lie inside the volume), and assembles the system
  // (factorized only for laplacian_coordinates; rotated_edges is solved iteratively).
  // Bones that the volume does not surround (fingers, face...) are left out: a bone is active
  // when half its length, or two sample spacings of it, lie inside the volume.
  // Throws Error(invalid_argument) for malformed input, Error(degenerate_input) for an empty
  // volume, Error(no_overlap) when no bone lies inside the volume, Error(solver_failed).
  void precompute(const TetVolume& volume, const Skeleton& garment_skeleton,
                  double sample_spacing_m);
  // Deformed tet vertex positions for the body skeleton S_H (same joints as S_G). Only the
  // right-hand side depends on S_H, so a new body skeleton costs one solve.
  // Throws Error(not_ready) before precompute(), Error(invalid_argument) for a skeleton of
  // another size or with non-finite positions, Error(solver_failed) if the solve diverges.
  MatX3 deform(const Skeleton& body_skeleton) const;

  // Per-bone rotations for S_H as deform() uses them (exposed for tests and the viewer).
  BoneRotations bone_rotations(const Skeleton& body_skeleton) const;

  // Chooses the energy (default rotated_edges); precompute() must follow.
  void set_energy(AlignEnergy energy) {
    energy_ = energy;
    ready_ = false;
  }

  // As-rigid-as-possible passes after the skeleton-driven solve (rotated_edges only; 0: the
  // paper's linear solve alone).
  void set_rigidity_passes(int passes) { rigidity_passes_ = std::clamp(passes, 0, 50); }

  const std::vector<int>& vertex_bone() const { return vertex_bone_; }  // -1: none
  const std::vector<double>& vertex_bone_param() const { return vertex_s_; }  // s in [0,1]
  const std::vector<int>& active_bones() const { return active_bones_; }
  int constraint_count() const { return constraint_count_; }
  double constraint_weight() const { return lambda_; }
  // Conjugate-gradient iterations of the last deform() (rotated_edges; 0 for a direct solve).
  int solve_iterations() const { return last_iterations_; }
  // Positions of the constraints in S_G's frame (joints first, then bone samples), #C by 3.
  const MatX3& constraint_positions() const { return constraint_rest_; }

 private:
  // The steps of precompute(), in order.
  void find_active_bones(const TetVolume& volume, double sample_spacing_m);
  void find_joints(const Skeleton& garment_skeleton);
  void segment_volume();
  void add_constraints(const TetVolume& volume, double sample_spacing_m);
  void build_system(const TetVolume& volume);
  Vec3 end_position(int e) const;   // bone end e (2 b: head, 2 b + 1: tail) of the garment skeleton
  Vec3 bone_dir(int b) const;
  struct TargetTerm {  // one term of a constraint's target: weight * (point at s on bone)
    int bone;
    double s, weight;
  };

  std::vector<int> vertex_bone_;
  std::vector<double> vertex_s_;
  std::vector<int> active_bones_;
  int constraint_count_ = 0;

  AlignEnergy energy_ = AlignEnergy::rotated_edges;
  int bone_count_ = 0;
  std::vector<char> active_;
  std::vector<double> inside_length_m_;  // per bone: length inside the volume (joint weights)
  VecX constraint_weight_;               // per constraint, in (0, 1]: low near bending joints
  std::vector<int> end_joint_;           // per bone end (2 b + 0 head, 2 b + 1 tail): joint id
  std::vector<std::vector<int>> joint_ends_;  // per joint: active bone ends that meet there
  MatX3 garment_head_, garment_tail_;

  MatX3 rest_;                              // tet vertices V
  std::vector<Eigen::Vector2i> edges_;      // tet edges
  // The tet graph of the last volume (its Laplacian K and connected components): a new
  // skeleton on the same volume reuses it.
  MatX4i graph_tets_;
  SparseMat graph_;
  std::vector<int> graph_component_;
  std::vector<int> edge_at_;   // per non-zero of graph_: its edge in edges_, -1 on the diagonal
  int edge_between(int i, int j) const;   // index in edges_, -1 if i and j share none
  SparseMat laplacian_;                     // L (laplacian_coordinates only)
  MatX3 laplacian_coords_;                  // d = L V (laplacian_coordinates only)
  SparseMat constraint_matrix_t_;           // A^T, #N by #C, barycentric weights (Eq. 2)
  std::vector<int> target_begin_;           // CSR over target_terms_, #C + 1
  std::vector<TargetTerm> target_terms_;
  MatX3 constraint_rest_;
  std::vector<int> free_vertices_;          // vertices of components with no constraint
  double lambda_ = 0, free_lambda_ = 0;
  bool ready_ = false;
  SparseMat system_;       // rotated_edges: K + lambda A^T A (+ pulls), solved iteratively
  VecX inverse_diagonal_;  // its Jacobi preconditioner
  std::unique_ptr<Eigen::SimplicialLDLT<SparseMat>> ldlt_;  // laplacian_coordinates
  mutable int last_iterations_ = 0;
  int rigidity_passes_ = 0;
};

}  // namespace gf
