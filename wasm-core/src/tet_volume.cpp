#include "tet_volume.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>

namespace gf {

namespace {

// One of the 6 tets of the Kuhn (Freudenthal) split of the unit cube: the path from corner 0
// to corner 7 along axes a, b, c. Corner code: bit 0 = +x, bit 1 = +y, bit 2 = +z. Every cube
// uses the same split, so the triangles on a shared face match (§4.2 step 4).
struct LocalTet {
  std::array<int, 3> axes;      // a, b, c: the tet holds the points with u_a >= u_b >= u_c
  std::array<int, 4> corner;    // corners in T's column order (positively oriented)
  std::array<int, 4> path_pos;  // for each column, its position 0..3 along the path
};

Vec3 corner_offset(int code) { return Vec3(code & 1, (code >> 1) & 1, (code >> 2) & 1); }

std::array<LocalTet, 6> make_kuhn_tets() {
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  std::array<LocalTet, 6> tets;
  for (int t = 0; t < 6; ++t) {
    LocalTet& lt = tets[t];
    lt.axes = {perms[t][0], perms[t][1], perms[t][2]};
    const int c1 = 1 << lt.axes[0], c2 = c1 | (1 << lt.axes[1]);
    lt.corner = {0, c1, c2, 7};
    lt.path_pos = {0, 1, 2, 3};
    const Vec3 e1 = corner_offset(c1), e2 = corner_offset(c2), e3 = corner_offset(7);
    if (e1.dot(e2.cross(e3)) < 0) {  // odd permutation: swap the last two corners
      std::swap(lt.corner[2], lt.corner[3]);
      std::swap(lt.path_pos[2], lt.path_pos[3]);
    }
  }
  return tets;
}

const std::array<LocalTet, 6>& kuhn_tets() {
  static const std::array<LocalTet, 6> tets = make_kuhn_tets();
  return tets;
}

// Local tet and barycentric coordinates (in T's column order) of the point with cube
// coordinates u in [0,1]^3. Closed form for Kuhn tets: along the path the weights are
// 1 - u_a, u_a - u_b, u_b - u_c, u_c, all >= 0 for the tet whose axis order sorts u.
int kuhn_locate(const Vec3& u, Vec4& bary) {
  const auto& tets = kuhn_tets();
  int t = 0;
  for (; t < 5; ++t) {
    const auto& a = tets[t].axes;
    if (u[a[0]] >= u[a[1]] && u[a[1]] >= u[a[2]]) break;
  }
  const auto& a = tets[t].axes;
  const double path[4] = {1.0 - u[a[0]], u[a[0]] - u[a[1]], u[a[1]] - u[a[2]], u[a[2]]};
  for (int k = 0; k < 4; ++k) bary[k] = std::max(0.0, path[tets[t].path_pos[k]]);
  bary /= bary.sum();
  return t;
}

enum : uint8_t { kUnknown = 0, kTouched = 1, kOutside = 2 };

struct Grid {
  Vec3 origin;
  double h;
  Eigen::Vector3i dims;
  int index(int i, int j, int k) const { return i + dims[0] * (j + dims[1] * k); }
  int cell(double x, int axis) const {
    return std::clamp(int(std::floor(x)), 0, dims[axis] - 1);
  }
};

// Flags every voxel that the triangle (a, b, c) touches: a conservative triangle / cube
// overlap test by the separating axis theorem (3 box normals, by the voxel range; the triangle
// normal; the 9 edge-axis cross products), with the projections of the triangle precomputed.
void rasterize_triangle(const Grid& g, const Vec3& a, const Vec3& b, const Vec3& c,
                        std::vector<uint8_t>& state) {
  const double slack = 1e-6;
  const Vec3 lo = (a.cwiseMin(b).cwiseMin(c) - g.origin) / g.h;
  const Vec3 hi = (a.cwiseMax(b).cwiseMax(c) - g.origin) / g.h;
  int l[3], u[3];
  for (int k = 0; k < 3; ++k) {
    l[k] = g.cell(lo[k] - slack, k);
    u[k] = g.cell(hi[k] + slack, k);
  }
  if (l[0] == u[0] && l[1] == u[1] && l[2] == u[2]) {  // inside one voxel
    state[g.index(l[0], l[1], l[2])] = kTouched;
    return;
  }
  // Slightly enlarged half size: a vertex on a voxel face touches both voxels.
  const double half = 0.5 * g.h * (1.0 + 1e-6);
  struct Axis {
    Vec3 dir;
    double lo, hi, r;  // triangle's projection interval, box's projection radius
  };
  Axis axes[10];
  int n_axes = 0;
  auto add_axis = [&](const Vec3& d) {
    const double p0 = d.dot(a), p1 = d.dot(b), p2 = d.dot(c);
    axes[n_axes++] = {d, std::min({p0, p1, p2}), std::max({p0, p1, p2}), half * d.cwiseAbs().sum()};
  };
  const Vec3 e[3] = {b - a, c - b, a - c};
  add_axis(e[0].cross(e[1]));
  for (const Vec3& ei : e) {
    add_axis(Vec3(0, -ei.z(), ei.y()));
    add_axis(Vec3(ei.z(), 0, -ei.x()));
    add_axis(Vec3(-ei.y(), ei.x(), 0));
  }
  for (int k = l[2]; k <= u[2]; ++k)
    for (int j = l[1]; j <= u[1]; ++j)
      for (int i = l[0]; i <= u[0]; ++i) {
        uint8_t& s = state[g.index(i, j, k)];
        if (s == kTouched) continue;
        const Vec3 centre = g.origin + g.h * Vec3(i + 0.5, j + 0.5, k + 0.5);
        bool overlap = true;
        for (int x = 0; x < n_axes && overlap; ++x) {
          const double pc = axes[x].dir.dot(centre);
          overlap = axes[x].lo - pc <= axes[x].r && axes[x].hi - pc >= -axes[x].r;
        }
        if (overlap) s = kTouched;
      }
}

// §4.2 step 3: everything reachable from the grid boundary without crossing a touched voxel
// is outside. 6-connected, iterative.
void flood_fill_outside(const Grid& g, std::vector<uint8_t>& state) {
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  std::vector<int> stack;
  auto push = [&](int i, int j, int k) {
    uint8_t& s = state[g.index(i, j, k)];
    if (s != kUnknown) return;
    s = kOutside;
    stack.push_back(g.index(i, j, k));
  };
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        if (i == 0 || j == 0 || k == 0 || i == nx - 1 || j == ny - 1 || k == nz - 1)
          push(i, j, k);
  while (!stack.empty()) {
    const int v = stack.back();
    stack.pop_back();
    const int i = v % nx, j = (v / nx) % ny, k = v / (nx * ny);
    if (i > 0) push(i - 1, j, k);
    if (i + 1 < nx) push(i + 1, j, k);
    if (j > 0) push(i, j - 1, k);
    if (j + 1 < ny) push(i, j + 1, k);
    if (k > 0) push(i, j, k - 1);
    if (k + 1 < nz) push(i, j, k + 1);
  }
}

void check_garment(const TriMesh& g, double h) {
  if (g.V.rows() == 0 || g.F.rows() == 0)
    throw Error(Status::degenerate_input, "the garment has no vertices or no faces");
  if (!g.V.allFinite())
    throw Error(Status::invalid_argument, "the garment has non-finite vertex positions");
  if (g.F.minCoeff() < 0 || g.F.maxCoeff() >= g.V.rows())
    throw Error(Status::invalid_argument, "a garment face refers to a vertex out of range");
  if (!(h > 0) || !std::isfinite(h))
    throw Error(Status::invalid_argument, "the voxel size must be a positive number of metres");
}

}  // namespace

std::vector<std::vector<int>> boundary_loops(const MatX3i& F) {
  // A boundary edge is an undirected edge used by one face; it keeps that face's direction.
  // Half-edges are bucketed by their smaller vertex, so duplicates are found in tiny buckets.
  const int n = F.rows() > 0 ? F.maxCoeff() + 1 : 0;
  std::vector<int> first(size_t(n) + 1, 0);
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      if (a != b) ++first[size_t(std::min(a, b)) + 1];
    }
  for (int v = 0; v < n; ++v) first[size_t(v) + 1] += first[size_t(v)];
  std::vector<std::pair<int, int>> bucket(static_cast<size_t>(first[size_t(n)]));  // (from, to)
  std::vector<int> fill(first.begin(), first.end() - 1);
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = F(f, k), b = F(f, (k + 1) % 3);
      if (a != b) bucket[size_t(fill[size_t(std::min(a, b))]++)] = {a, b};
    }
  std::vector<std::pair<int, int>> edges;  // boundary edges (from, to)
  for (int v = 0; v < n; ++v)
    for (int i = first[size_t(v)]; i < first[size_t(v) + 1]; ++i) {
      const int other = std::max(bucket[size_t(i)].first, bucket[size_t(i)].second);
      int uses = 0;
      for (int j = first[size_t(v)]; j < first[size_t(v) + 1]; ++j)
        uses += std::max(bucket[size_t(j)].first, bucket[size_t(j)].second) == other;
      if (uses == 1) edges.push_back(bucket[size_t(i)]);
    }

  // Incident boundary edges per vertex (either direction: flipped faces must not cut a loop).
  std::sort(edges.begin(), edges.end());
  std::vector<std::pair<int, int>> incident;  // (vertex, edge)
  incident.reserve(edges.size() * 2);
  for (size_t e = 0; e < edges.size(); ++e) {
    incident.emplace_back(edges[e].first, int(e));
    incident.emplace_back(edges[e].second, int(e));
  }
  std::sort(incident.begin(), incident.end());
  std::vector<bool> used(edges.size(), false);
  // An unused boundary edge at v, preferring one that leaves v in the faces' direction;
  // returns the vertex at its other end, or -1.
  auto step = [&](int v) -> int {
    auto it = std::lower_bound(incident.begin(), incident.end(), std::make_pair(v, -1));
    int pick = -1;
    for (; it != incident.end() && it->first == v; ++it) {
      const int e = it->second;
      if (used[size_t(e)]) continue;
      if (pick < 0 || edges[size_t(e)].first == v) pick = e;
      if (edges[size_t(e)].first == v) break;
    }
    if (pick < 0) return -1;
    used[size_t(pick)] = true;
    return edges[size_t(pick)].first == v ? edges[size_t(pick)].second : edges[size_t(pick)].first;
  };
  std::vector<std::vector<int>> loops;
  for (size_t e = 0; e < edges.size(); ++e) {
    if (used[e]) continue;
    used[e] = true;
    const int start = edges[e].first;
    std::vector<int> loop{start};
    int cur = edges[e].second;
    bool closed = false;
    for (size_t steps = 0; steps <= edges.size(); ++steps) {
      if (cur == start) {
        closed = true;
        break;
      }
      loop.push_back(cur);
      cur = step(cur);
      if (cur < 0) break;
    }
    if (!closed) {  // open chain: extend it backwards from its start as well
      std::vector<int> back;
      for (int v = step(start); v >= 0 && back.size() <= edges.size(); v = step(v))
        back.push_back(v);
      loop.insert(loop.begin(), back.rbegin(), back.rend());
    }
    loops.push_back(std::move(loop));
  }
  return loops;
}

namespace {

// Voxels of G classified by §4.2 steps 1-3: touched (by G or a cap), outside, or inside.
struct Classified {
  std::vector<uint8_t> state;
  int loops_capped = 0, cap_triangles = 0;
};

// §4.2 step 2: the grid over G's bounding box (caps lie inside it), padded by one voxel so that
// the flood fill starts from a layer outside everything.
Grid make_grid(const TriMesh& garment, double h, int max_voxels) {
  const Eigen::Array3d lo = garment.V.colwise().minCoeff().transpose().array();
  const Eigen::Array3d hi = garment.V.colwise().maxCoeff().transpose().array();
  const double n_voxels_real = ((hi - lo) / h + 3.0).prod();
  if (!(n_voxels_real <= double(max_voxels)))
    throw Error(Status::degenerate_input,
                "the voxel size is too small for this garment: its bounding box would need "
                "about " + std::to_string(int64_t(std::min(n_voxels_real, 1e18))) +
                    " voxels (at most " + std::to_string(max_voxels) + ")");
  Grid g;
  g.h = h;
  g.origin = (lo - h).matrix();
  for (int k = 0; k < 3; ++k) g.dims[k] = std::max(1, int(std::ceil((hi[k] - lo[k]) / h))) + 2;
  return g;
}

Classified classify_voxels(const TriMesh& garment, const Grid& g) {
  Classified out;
  // §4.2 step 1: cap every boundary loop (a fan from its centroid).
  std::vector<std::vector<int>> loops = boundary_loops(garment.F);
  std::vector<Vec3> cap_centroid(loops.size(), Vec3::Zero());
  for (size_t l = 0; l < loops.size(); ++l) {
    if (loops[l].size() < 3) continue;
    for (int v : loops[l]) cap_centroid[l] += garment.V.row(v).transpose();
    cap_centroid[l] /= double(loops[l].size());
    out.cap_triangles += int(loops[l].size());
    ++out.loops_capped;
  }
  out.state.assign(size_t(g.dims.prod()), kUnknown);
  std::vector<uint8_t>& state = out.state;
  for (int f = 0; f < garment.F.rows(); ++f)
    rasterize_triangle(g, garment.V.row(garment.F(f, 0)), garment.V.row(garment.F(f, 1)),
                       garment.V.row(garment.F(f, 2)), state);
  for (size_t l = 0; l < loops.size(); ++l) {
    const auto& loop = loops[l];
    if (loop.size() < 3) continue;
    for (size_t i = 0; i < loop.size(); ++i)
      rasterize_triangle(g, cap_centroid[l], garment.V.row(loop[i]),
                         garment.V.row(loop[(i + 1) % loop.size()]), state);
  }
  // Every garment vertex (isolated ones too) must lie in a valid voxel.
  for (int v = 0; v < garment.V.rows(); ++v) {
    const Vec3 q = (garment.V.row(v).transpose() - g.origin) / g.h;
    state[g.index(g.cell(q.x(), 0), g.cell(q.y(), 1), g.cell(q.z(), 2))] = kTouched;
  }
  // §4.2 step 3.
  flood_fill_outside(g, state);
  return out;
}

// Number of distinct voxel corners of the valid voxels (the tet vertex count).
int count_nodes(const Grid& g, const Classified& c) {
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  std::vector<uint8_t> used(size_t(nx + 1) * (ny + 1) * (nz + 1), 0);
  int nodes = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        if (c.state[size_t(g.index(i, j, k))] == kOutside) continue;
        for (int q = 0; q < 8; ++q) {
          uint8_t& u = used[size_t((i + (q & 1)) +
                                   (nx + 1) * ((j + ((q >> 1) & 1)) + (ny + 1) * (k + (q >> 2))))];
          nodes += !u;
          u = 1;
        }
      }
  return nodes;
}

// The paper's volume: every valid voxel once; corners shared by position.
void tetrahedralize_voxels(const Grid& g, const std::vector<uint8_t>& state, TetVolume& vol) {
  const int nx = g.dims[0], ny = g.dims[1], nz = g.dims[2];
  std::vector<int> corner_node(size_t(nx + 1) * (ny + 1) * (nz + 1), -1);
  auto corner_index = [&](int i, int j, int k) { return i + (nx + 1) * (j + (ny + 1) * k); };
  int n_valid = 0;
  for (uint8_t s : state) {
    n_valid += s != kOutside;
    vol.surface_voxels += s == kTouched;
  }
  vol.valid_voxels = n_valid;
  vol.T.resize(6 * n_valid, 4);
  vol.voxel_first_tet.assign(state.size(), -1);
  std::vector<Eigen::Vector3i> node_cell;
  node_cell.reserve(size_t(n_valid) * 2);
  const auto& tets = kuhn_tets();
  int t = 0;
  for (int k = 0; k < nz; ++k)
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const int v = g.index(i, j, k);
        if (state[size_t(v)] == kOutside) continue;
        int node[8];
        for (int c = 0; c < 8; ++c) {
          const int ci = i + (c & 1), cj = j + ((c >> 1) & 1), ck = k + ((c >> 2) & 1);
          int& id = corner_node[size_t(corner_index(ci, cj, ck))];
          if (id < 0) {
            id = int(node_cell.size());
            node_cell.emplace_back(ci, cj, ck);
          }
          node[c] = id;
        }
        vol.voxel_first_tet[size_t(v)] = t;
        for (const LocalTet& lt : tets) {
          for (int c = 0; c < 4; ++c) vol.T(t, c) = node[lt.corner[c]];
          ++t;
        }
      }
  vol.V.resize(int(node_cell.size()), 3);
  for (int n = 0; n < int(node_cell.size()); ++n)
    vol.V.row(n) = (g.origin + g.h * node_cell[size_t(n)].cast<double>()).transpose();
}

}  // namespace

TetVolume build_tet_volume(const TriMesh& garment, double voxel_size_m, int max_voxels) {
  check_garment(garment, voxel_size_m);
  const double h = voxel_size_m;
  const Grid g = make_grid(garment, h, max_voxels);
  const Classified c = classify_voxels(garment, g);  // §4.2 steps 1-3
  TetVolume vol;
  vol.voxel_size_m = h;
  vol.origin = g.origin;
  vol.dims = g.dims;
  vol.boundary_loop_count = c.loops_capped;
  vol.cap_triangles = c.cap_triangles;
  tetrahedralize_voxels(g, c.state, vol);  // §4.2 step 4

  // §4.2 step 5: encode every garment vertex in its tet (Eq. 2).
  vol.garment_tet.resize(garment.V.rows());
  vol.garment_bary.resize(garment.V.rows(), 4);
  for (int v = 0; v < garment.V.rows(); ++v) {
    int tet;
    Vec4 bary;
    if (!vol.locate(garment.V.row(v).transpose(), tet, bary))
      throw Error(Status::internal, "a garment vertex fell outside its own volume");
    vol.garment_tet[v] = tet;
    vol.garment_bary.row(v) = bary.transpose();
  }
  return vol;
}

bool TetVolume::locate(const Vec3& p, int& tet, Vec4& bary) const {
  if (voxel_first_tet.empty() || !p.allFinite()) return false;
  const Vec3 q = (p - origin) / voxel_size_m;
  const double eps = 1e-9;
  int base[3], alt[3];
  for (int k = 0; k < 3; ++k) {
    base[k] = int(std::floor(q[k]));
    const double frac = q[k] - base[k];
    alt[k] = frac < eps ? base[k] - 1 : (frac > 1 - eps ? base[k] + 1 : base[k]);
  }
  // The voxel holding p, then (for p on a voxel face) its neighbours across that face.
  for (int m = 0; m < 8; ++m) {
    int c[3];
    bool distinct = true;
    for (int k = 0; k < 3; ++k) {
      c[k] = (m >> k) & 1 ? alt[k] : base[k];
      if (((m >> k) & 1) && alt[k] == base[k]) distinct = false;
    }
    if (!distinct) continue;
    if (c[0] < 0 || c[1] < 0 || c[2] < 0 || c[0] >= dims[0] || c[1] >= dims[1] ||
        c[2] >= dims[2])
      continue;
    const int first = voxel_first_tet[size_t(voxel_index(c[0], c[1], c[2]))];
    if (first < 0) continue;
    const Vec3 u = (q - Vec3(c[0], c[1], c[2])).cwiseMax(0.0).cwiseMin(1.0);
    tet = first + kuhn_locate(u, bary);
    return true;
  }
  return false;
}

double default_voxel_size(const TriMesh& garment) {
  check_garment(garment, 1.0);
  // Measured on the MakeHuman garments (A pose, 1.2-8.4k vertices): no garment vertex shares a
  // tet node with one more than 15 cm away along the surface (arm and torso, the two legs) for
  // voxels of 1.5-3 cm; more than 8 cm away (across a sleeve or thigh): none at 2 cm, about 1 %
  // at 2.5 cm, 7-10 % at 3 cm. Tet vertex counts fall with about h^-2.5 (t-shirt 5.5k nodes at
  // 2 cm, 3.2k at 2.5 cm; the 8.4k-vertex shirt+jeans 15k and 8.6k) and the graph Laplacian
  // factorization of the alignment grows faster than that. So: the size that gives about
  // kNodeBudget nodes, from one trial count at 2 cm, kept within [1 cm, 2.5 cm].
  const double kNodeBudget = 6000, kExponent = 2.5, kTrial = 0.02, kMin = 0.01, kMax = 0.025;
  // Never a grid beyond 2M voxels (a garment in the wrong units would otherwise throw).
  const Eigen::Array3d ext =
      (garment.V.colwise().maxCoeff() - garment.V.colwise().minCoeff()).transpose().array();
  auto voxels_at = [&](double h) { return ((ext / h) + 3.0).prod(); };
  double floor_h = 1e-6;
  while (voxels_at(floor_h) > 2e6) floor_h *= 1.25;
  const double trial = std::max(kTrial, floor_h);
  const Grid grid = make_grid(garment, trial, 4000000);
  const int nodes = count_nodes(grid, classify_voxels(garment, grid));
  double h = trial * std::pow(std::max(nodes, 1) / kNodeBudget, 1.0 / kExponent);
  h = std::clamp(h, kMin, kMax);
  return std::max(h, floor_h);
}

std::vector<int> inverted_tets(const MatX4i& T, const MatX3& X) {
  std::vector<int> inverted;
  for (int t = 0; t < T.rows(); ++t) {
    const Vec3 a = X.row(T(t, 0)), b = X.row(T(t, 1)), c = X.row(T(t, 2)), d = X.row(T(t, 3));
    if (!((b - a).cross(c - a).dot(d - a) > 0)) inverted.push_back(t);
  }
  return inverted;
}

MatX3 decode_garment(const TetVolume& vol, const MatX3& tet_vertices) {
  if (tet_vertices.rows() != vol.V.rows())
    throw Error(Status::invalid_argument,
                "decode_garment needs one position per tet vertex (" +
                    std::to_string(vol.V.rows()) + "), got " +
                    std::to_string(tet_vertices.rows()));
  MatX3 out(vol.garment_tet.size(), 3);
  for (int v = 0; v < vol.garment_tet.size(); ++v) {
    const int t = vol.garment_tet[v];
    Vec3 p = Vec3::Zero();
    for (int k = 0; k < 4; ++k)
      p += vol.garment_bary(v, k) * tet_vertices.row(vol.T(t, k)).transpose();
    out.row(v) = p.transpose();
  }
  return out;
}

}  // namespace gf
