#include "skeleton_tree.h"

#include <algorithm>

namespace gf {

std::vector<int> ancestors(const Skeleton& s, int b) {
  std::vector<int> out;
  for (int guard = 0; b >= 0 && guard <= s.size(); ++guard, b = s.parent[size_t(b)]) out.push_back(b);
  return out;
}

int common_ancestor(const Skeleton& s, int a, int b) {
  const std::vector<int> pa = ancestors(s, a);
  for (int x : ancestors(s, b))
    if (std::find(pa.begin(), pa.end(), x) != pa.end()) return x;
  return -1;
}

FeetAndTop feet_and_top(const Skeleton& s) {
  FeetAndTop out;
  for (int b = 0; b < s.size(); ++b) {
    const int k = s.head(b, 0) >= 0 ? 0 : 1;
    if (out.foot[k] < 0 || s.head(b, 1) < s.head(out.foot[k], 1)) out.foot[k] = b;
    if (out.top < 0 || s.head(b, 1) > s.head(out.top, 1)) out.top = b;
  }
  if (out.foot[0] >= 0 && out.foot[1] >= 0) out.pelvis = common_ancestor(s, out.foot[0], out.foot[1]);
  return out;
}

}  // namespace gf
