// Core value types shared by every stage of the fit. Units: metres, +Y up, body faces +Z.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <stdexcept>
#include <string>
#include <vector>

namespace gf {

using Vec3 = Eigen::Vector3d;
using Vec2 = Eigen::Vector2d;
using Vec4 = Eigen::Vector4d;
using Quat = Eigen::Quaterniond;
using VecX = Eigen::VectorXd;
using VecXi = Eigen::VectorXi;
using MatX3 = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;   // #V by 3 positions
using MatX4 = Eigen::Matrix<double, Eigen::Dynamic, 4, Eigen::RowMajor>;   // #V by 4 weights
using MatX3i = Eigen::Matrix<int, Eigen::Dynamic, 3, Eigen::RowMajor>;     // #F by 3 triangles
using MatX4i = Eigen::Matrix<int, Eigen::Dynamic, 4, Eigen::RowMajor>;     // #T by 4 tetrahedra

// A triangle mesh: V #V by 3 positions (m), F #F by 3 vertex indices, counter-clockwise seen
// from outside.
struct TriMesh {
  MatX3 V;
  MatX3i F;
};

// A skeleton as a list of bones: bone i runs from head.row(i) (its joint) to tail.row(i).
// parent[i] < i, or -1 for a root. Tails are always filled in by the caller (for a joint with
// one child the child's head, for a leaf its given tail, or its head for a zero-length bone).
struct Skeleton {
  std::vector<int> parent;
  MatX3 head;
  MatX3 tail;
  std::vector<std::string> names;  // may be empty; used only to find landmarks (loading regions)
  // May be empty: each bone's rotation from its rest pose, as a rig gives it. Joint positions
  // alone cannot tell how a bone is twisted about itself; this can.
  std::vector<Quat> rotation;
  int size() const { return int(parent.size()); }
};

// Status codes that cross the WASM boundary (see boundary.cpp; core.ts STATUS_NAMES, checked by check:core).
enum class Status : int {
  ok = 0,
  invalid_argument = 1,   // malformed input: NaN, indices out of range, size mismatch
  degenerate_input = 2,   // valid but unusable: zero-area mesh, empty volume
  no_overlap = 3,         // garment and body do not overlap / plane misses the garment
  not_ready = 4,          // a stage was run before the stages it needs
  solver_failed = 5,      // factorization failed
  out_of_memory = 6,
  internal = 7,
};

// Thrown inside the core; caught at the boundary and turned into a code plus a message.
struct Error : std::runtime_error {
  Status status;
  Error(Status s, const std::string& message) : std::runtime_error(message), status(s) {}
};

}  // namespace gf
