// Walks over a skeleton's parent tree, and the parts of a standing human found from the
// joints' places alone (rigs name their bones differently): shared by the default loading
// regions and the garment skeleton.
#pragma once
#include <vector>

#include "types.h"

namespace gf {

// Bones from b up to its root, b first (bounded, so a malformed parent list cannot loop).
std::vector<int> ancestors(const Skeleton& s, int b);
// The lowest bone that is an ancestor of both a and b (either may be it), or -1.
int common_ancestor(const Skeleton& s, int a, int b);

// The lowest joint on each side (+X, the body's left, first), the highest joint, and the
// feet's common ancestor (the pelvis); -1 where not found.
struct FeetAndTop {
  int foot[2] = {-1, -1};
  int top = -1;
  int pelvis = -1;
};
FeetAndTop feet_and_top(const Skeleton& s);

}  // namespace gf
