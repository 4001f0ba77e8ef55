#include "weld.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

#include "disjoint_sets.h"

namespace gf {

namespace {

// The smaller index becomes the root, so every set is named by its first input vertex.
void unite(std::vector<int>& parent, int a, int b) {
  a = find_root(parent, a);
  b = find_root(parent, b);
  if (a == b) return;
  if (a < b) parent[b] = a;
  else parent[a] = b;
}

using Cell = std::array<long long, 3>;

// Vertices on an edge used by exactly one face. Edges are bucketed by their smaller vertex
// (a counting sort: linear time), then each small bucket is scanned for repeats.
std::vector<char> boundary_vertices(const MatX3i& F, int nv) {
  std::vector<int> start(nv + 1, 0);
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++start[std::min(F(f, k), F(f, (k + 1) % 3)) + 1];
  for (int i = 0; i < nv; ++i) start[i + 1] += start[i];
  std::vector<int> other(start[nv]), fill(start.begin(), start.end() - 1);
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int i = F(f, k), j = F(f, (k + 1) % 3);
      other[fill[std::min(i, j)]++] = std::max(i, j);
    }
  std::vector<char> on_boundary(nv, 0);
  for (int i = 0; i < nv; ++i) {
    auto first = other.begin() + start[i], last = other.begin() + start[i + 1];
    std::sort(first, last);
    for (auto it = first; it != last;) {
      auto run = it;
      while (run != last && *run == *it) ++run;
      if (run - it == 1) on_boundary[i] = on_boundary[*it] = 1;
      it = run;
    }
  }
  return on_boundary;
}

}  // namespace

Welded weld_boundaries(const TriMesh& garment, double tolerance_m) {
  const MatX3& V = garment.V;
  const MatX3i& F = garment.F;
  const int nv = int(V.rows());
  if (!(tolerance_m > 0) || !std::isfinite(tolerance_m))
    throw Error(Status::invalid_argument, "weld tolerance must be a positive length in metres");
  if (!V.allFinite())
    throw Error(Status::invalid_argument, "garment has non-finite vertex positions");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= nv))
    throw Error(Status::invalid_argument, "garment has face indices out of range");
  if (nv > 0 && V.cwiseAbs().maxCoeff() / tolerance_m > 1e15)
    throw Error(Status::invalid_argument, "weld tolerance is too small for the garment's size");

  // Hash grid of boundary vertices with cells of the tolerance: close pairs are in
  // neighbouring cells. Sorted cells instead of a hash map: deterministic and compact.
  const std::vector<char> on_boundary = boundary_vertices(F, nv);
  std::vector<std::pair<Cell, int>> grid;
  for (int i = 0; i < nv; ++i)
    if (on_boundary[i]) {
      Cell c;
      for (int k = 0; k < 3; ++k) c[k] = (long long)std::floor(V(i, k) / tolerance_m);
      grid.emplace_back(c, i);
    }
  std::sort(grid.begin(), grid.end());

  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  const double tol2 = tolerance_m * tolerance_m;
  for (const auto& [cell, i] : grid)
    for (int dx = -1; dx <= 1; ++dx)
      for (int dy = -1; dy <= 1; ++dy)
        for (int dz = -1; dz <= 1; ++dz) {
          const Cell nb = {cell[0] + dx, cell[1] + dy, cell[2] + dz};
          auto it = std::lower_bound(grid.begin(), grid.end(), std::make_pair(nb, -1));
          for (; it != grid.end() && it->first == nb; ++it) {
            const int j = it->second;
            if (j > i && (V.row(i) - V.row(j)).squaredNorm() < tol2) unite(parent, i, j);
          }
        }

  Welded out;
  out.to_welded.resize(nv);
  std::vector<int> id(nv, -1);
  int count = 0;
  for (int i = 0; i < nv; ++i) {
    const int r = find_root(parent, i);   // r <= i: already numbered when r < i
    if (id[r] < 0) id[r] = count++;
    out.to_welded[i] = id[r];
  }
  out.mesh.V = MatX3::Zero(count, 3);
  std::vector<int> multiplicity(count, 0);
  for (int i = 0; i < nv; ++i) {
    out.mesh.V.row(out.to_welded[i]) += V.row(i);
    ++multiplicity[out.to_welded[i]];
  }
  for (int w = 0; w < count; ++w) out.mesh.V.row(w) /= multiplicity[w];
  out.seams = nv - count;

  out.face_to_welded = VecXi::Constant(F.rows(), -1);
  out.mesh.F.resize(F.rows(), 3);
  int nf = 0;
  for (int f = 0; f < F.rows(); ++f) {
    const int a = out.to_welded[F(f, 0)], b = out.to_welded[F(f, 1)], c = out.to_welded[F(f, 2)];
    if (a == b || b == c || c == a) continue;   // an edge shorter than the tolerance collapsed
    out.mesh.F.row(nf) << a, b, c;
    out.face_to_welded[f] = nf++;
  }
  out.mesh.F.conservativeResize(nf, 3);
  return out;
}

MatX3 unweld(const Welded& welded, const MatX3& welded_positions) {
  if (welded_positions.rows() != welded.mesh.V.rows())
    throw Error(Status::invalid_argument,
                "unweld needs one position per welded vertex (got " +
                    std::to_string(welded_positions.rows()) + ", expected " +
                    std::to_string(welded.mesh.V.rows()) + ")");
  MatX3 out(welded.to_welded.size(), 3);
  for (Eigen::Index i = 0; i < welded.to_welded.size(); ++i)
    out.row(i) = welded_positions.row(welded.to_welded[i]);
  return out;
}

}  // namespace gf
