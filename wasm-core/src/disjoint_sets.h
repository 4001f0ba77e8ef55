// Union-find over indices 0..n-1 stored as a parent list (parent[i] == i at a root): welding
// vertices, grouping faces into pieces.
#pragma once
#include <vector>

namespace gf {

// The root of i's set, halving the path on the way.
inline int find_root(std::vector<int>& parent, int i) {
  while (parent[size_t(i)] != i) i = parent[size_t(i)] = parent[size_t(parent[size_t(i)])];
  return i;
}

}  // namespace gf
