#include "metrics.h"

#include <algorithm>
#include <cmath>
#include <iterator>
#include <numeric>

#include "mesh_geometry.h"
#include "self_crossing.h"

#include "disjoint_sets.h"

namespace gf {

namespace {

constexpr double kInsideTolerance_m = 0.001;    // 1 mm, both penetration directions
constexpr double kCoverRadius_m = 0.05;         // body vertices farther from G are not covered
constexpr double kSideOffset_m = 0.002;         // where each side of a face is probed
constexpr int kOrientationSamples = 1000;       // faces probed in all (see below)
constexpr int kMinPieceSamples = 64;            // but at least this many per piece

// Faces around each undirected edge, bucketed by the edge's smaller vertex (counting sort).
struct EdgeFaces {
  std::vector<int> start;   // per vertex, into half_edge
  std::vector<int> half_edge;   // 3 f + k, edge F(f,k) - F(f,(k+1)%3)
};

EdgeFaces edge_faces(const MatX3i& F, int nv) {
  EdgeFaces e;
  e.start.assign(nv + 1, 0);
  const int nf = int(F.rows());
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++e.start[std::min(F(f, k), F(f, (k + 1) % 3)) + 1];
  for (int v = 0; v < nv; ++v) e.start[v + 1] += e.start[v];
  e.half_edge.resize(3 * size_t(nf));
  std::vector<int> fill(e.start.begin(), e.start.end() - 1);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) e.half_edge[fill[std::min(F(f, k), F(f, (k + 1) % 3))]++] = 3 * f + k;
  return e;
}

int other_end(const MatX3i& F, int h) {
  return std::max(F(h / 3, h % 3), F(h / 3, (h % 3 + 1) % 3));
}

// Boundary vertices (on an edge with one face) and connected pieces (faces joined across edges
// with exactly two faces, as trimesh's face_adjacency does).
void garment_topology(const MatX3i& F, int nv, std::vector<char>& boundary,
                      std::vector<int>& piece) {
  const int nf = int(F.rows());
  const EdgeFaces e = edge_faces(F, nv);
  boundary.assign(nv, 0);
  std::vector<int> parent(nf);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<int> group;
  for (int v = 0; v < nv; ++v) {
    const int b0 = e.start[v], b1 = e.start[v + 1];
    for (int i = b0; i < b1; ++i) {
      const int other = other_end(F, e.half_edge[i]);
      bool seen = false;
      for (int j = b0; j < i && !seen; ++j) seen = other_end(F, e.half_edge[j]) == other;
      if (seen) continue;
      group.clear();
      for (int j = i; j < b1; ++j)
        if (other_end(F, e.half_edge[j]) == other) group.push_back(e.half_edge[j] / 3);
      if (group.size() == 1) boundary[v] = boundary[other] = 1;
      if (group.size() == 2) {
        const int a = find_root(parent, group[0]), b = find_root(parent, group[1]);
        if (a != b) parent[a] = b;
      }
    }
  }
  piece.resize(nf);
  for (int f = 0; f < nf; ++f) piece[f] = find_root(parent, f);
}

// Unit face normals of G flipped, per connected piece, to point out of the garment: the side of
// a face where G's own winding number is larger in magnitude is its inside (where the body
// belongs), as eval/metrics.py decides it.
// \note Only the sign of the per-piece sum matters, so the sum runs over an even stride of
//       each piece's faces: kOrientationSamples in all, shared by face count, at least
//       kMinPieceSamples per piece (two winding numbers per probed face would otherwise be the
//       metric's dominant cost).
MatX3 oriented_face_normals(const MatX3& V, const MatX3i& F, const std::vector<int>& piece,
                            const InsideTest& garment) {
  const int nf = int(F.rows());
  MatX3 n(nf, 3);
  for (int f = 0; f < nf; ++f) {
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Vec3 x = (b - a).cross(c - a);
    n.row(f) = x / (x.norm() + 1e-30);
  }
  std::vector<std::vector<int>> faces_of(nf);
  for (int f = 0; f < nf; ++f) faces_of[piece[f]].push_back(f);
  for (const std::vector<int>& faces : faces_of) {
    if (faces.empty()) continue;
    const size_t count = faces.size();
    const size_t share = size_t(kOrientationSamples) * count / size_t(nf);
    const size_t samples = std::min(count, std::max(share, size_t(kMinPieceSamples)));
    double balance = 0;   // sum over faces of |w_in| - |w_out|
    for (size_t s = 0; s < samples; ++s) {
      const int f = faces[s * count / samples];
      const Vec3 c = (V.row(F(f, 0)) + V.row(F(f, 1)) + V.row(F(f, 2))) / 3.0;
      const Vec3 off = kSideOffset_m * n.row(f).transpose();
      balance += std::abs(garment.winding_number(c - off)) - std::abs(garment.winding_number(c + off));
    }
    if (balance < 0)
      for (int f : faces) n.row(f) *= -1;
  }
  return n;
}

// Faces around each vertex.
std::vector<std::vector<int>> vertex_faces(const MatX3i& F, int nv) {
  std::vector<std::vector<int>> faces(nv);
  for (int f = 0; f < F.rows(); ++f)
    for (int k = 0; k < 3; ++k) faces[F(f, k)].push_back(f);
  return faces;
}

// The faces that hold the closest point cp: its triangle alone for a point inside it, the faces
// around the edge or vertex it lies on otherwise.
void faces_at(const MatX3i& F, const std::vector<std::vector<int>>& faces_of,
              const ClosestPoint& cp, std::vector<int>& out) {
  constexpr double kOnFeature = 1e-9;   // barycentric coordinate taken as zero
  out.clear();
  int corner[3], count = 0;
  for (int k = 0; k < 3; ++k)
    if (cp.bary[k] > kOnFeature) corner[count++] = F(cp.triangle, k);
  if (count == 3 || count == 0) {
    out.push_back(cp.triangle);
    return;
  }
  for (int f : faces_of[corner[0]]) {
    bool holds = true;
    for (int j = 1; j < count; ++j)
      holds &= F(f, 0) == corner[j] || F(f, 1) == corner[j] || F(f, 2) == corner[j];
    if (holds) out.push_back(f);
  }
}

// numpy.percentile(x, q) with linear interpolation; x is reordered.
double percentile(std::vector<double>& x, double q) {
  if (x.empty()) return 0;
  const double pos = q / 100.0 * double(x.size() - 1);
  const size_t lo = size_t(std::floor(pos));
  const size_t hi = std::min(lo + 1, x.size() - 1);
  std::nth_element(x.begin(), x.begin() + lo, x.end());
  const double a = x[lo];
  const double b = hi == lo ? a : *std::min_element(x.begin() + lo + 1, x.end());
  return a + (b - a) * (pos - double(lo));
}

}  // namespace

FitMetrics measure_fit(const TriMesh& rest, const MatX3& fitted, const TriMesh& body,
                       const InsideTest& body_inside, const VecX& region_t,
                       const RestGarment* designed, const BodyOuterSurface* outer) {
  const int nv = int(rest.V.rows()), nf = int(rest.F.rows());
  if (nv == 0 || nf == 0)
    throw Error(Status::invalid_argument, "The garment has no vertices or no faces.");
  if (fitted.rows() != nv)
    throw Error(Status::invalid_argument, "The fitted garment has a different vertex count than the input.");
  if (!fitted.allFinite() || !rest.V.allFinite())
    throw Error(Status::invalid_argument, "The garment has NaN or infinite coordinates.");
  if (body_inside.bvh().empty() || body.F.rows() == 0)
    throw Error(Status::invalid_argument, "The body has no faces.");
  if (region_t.size() != 0 && region_t.size() != body.V.rows())
    throw Error(Status::invalid_argument, "region_t must have one value per body vertex (or be empty).");
  if (outer && (int(outer->buried_vertex.size()) != body.V.rows() ||
                int(outer->buried_triangle.size()) != body.F.rows()))
    throw Error(Status::invalid_argument, "The body's outer surface is of another mesh.");
  const MatX3i& F = rest.F;
  const MatX3i& body_F = body_inside.bvh().triangles();
  FitMetrics m;

  // Garment vertices against the body: signed distance, and the closest body triangle.
  std::vector<double> gap(nv);
  std::vector<char> in_region(nv, 0);
  int inside = 0;
  for (int i = 0; i < nv; ++i) {
    ClosestPoint cp;
    const double s = body_inside.signed_distance(fitted.row(i).transpose(), &cp);
    inside += s < -kInsideTolerance_m;
    gap[i] = std::abs(s);
    if (region_t.size() && cp.triangle >= 0)
      for (int k = 0; k < 3; ++k) in_region[i] |= region_t[body_F(cp.triangle, k)] > 0;
  }
  m.garment_inside_body = double(inside) / nv;
  if (region_t.size()) {
    double sum = 0;
    for (int i = 0; i < nv; ++i)
      if (in_region[i]) {
        ++m.loading_vertices;
        sum += gap[i];
      }
    m.loading_contact_mm = m.loading_vertices ? sum / m.loading_vertices * 1000 : 0;
  }
  {
    std::vector<double> g = gap;
    const size_t h = g.size() / 2;
    std::nth_element(g.begin(), g.begin() + h, g.end());
    double med = g[h];
    if (g.size() % 2 == 0) med = 0.5 * (med + *std::max_element(g.begin(), g.begin() + h));
    m.gap_median_mm = med * 1000;
  }

  // Body vertices poking through the garment where the garment covers them.
  TriMesh garment{fitted, F};
  const InsideTest garment_inside(garment);
  std::vector<char> boundary;
  std::vector<int> piece;
  garment_topology(F, nv, boundary, piece);
  const MatX3 normal = oriented_face_normals(fitted, F, piece, garment_inside);
  // A body vertex outside G whose closest point of G is inside the body pokes through the
  // cloth. Otherwise the cloth is beside, around or under it, outside the body: a hand past a
  // folded cuff or a neck above a collar (closest point on the fold), a wrist inside a cuff's
  // lining (whose normal the garment's orientation turns towards the body), a hand resting on
  // a flap.
  // A closest point on an edge or a vertex of G is as close on every face around it, and
  // which of them decides is arbitrary (eval/metrics.py takes whichever its tree finds first):
  // the vertex counts as covered, and as outside, if it is so on any of them, an upper bound.
  const std::vector<std::vector<int>> faces_of = vertex_faces(F, nv);
  const auto off_boundary = [&](int t) {
    return !boundary[F(t, 0)] && !boundary[F(t, 1)] && !boundary[F(t, 2)];
  };
  std::vector<int> around;
  int covered = 0, through = 0, poking = 0;
  for (int v = 0; v < body.V.rows(); ++v) {
    // Skin inside another part of the body (an arm pressed into the torso) is no skin to cover.
    if (outer && outer->vertex_buried(v)) {
      ++m.body_buried_vertices;
      continue;
    }
    const Vec3 p = body.V.row(v);
    const ClosestPoint cp = garment_inside.bvh().closest(p, kCoverRadius_m);
    if (cp.triangle < 0 || !(cp.distance < kCoverRadius_m)) continue;
    faces_at(F, faces_of, cp, around);
    bool is_covered = false, is_outside = false;
    for (int t : around) {
      if (!off_boundary(t)) continue;
      is_covered = true;
      is_outside |= (p - cp.point).dot(normal.row(t).transpose()) > kInsideTolerance_m;
    }
    if (!is_covered) continue;
    ++covered;
    if (!is_outside) continue;
    ++through;
    poking += body_inside.signed_distance(cp.point) < -kInsideTolerance_m;
  }
  m.body_covered_vertices = covered;
  m.body_outside_garment = double(through) / std::max(1, covered);
  m.body_poking_through = double(poking) / std::max(1, covered);

  // Distortion against the input garment.
  const std::vector<Eigen::Vector2i> edges = mesh_edges(F);
  std::vector<double> strain;
  strain.reserve(edges.size());
  for (const auto& e : edges) {
    const double l0 = (rest.V.row(e[0]) - rest.V.row(e[1])).norm();
    if (!(l0 > 1e-9)) continue;
    strain.push_back(std::abs((fitted.row(e[0]) - fitted.row(e[1])).norm() / l0 - 1));
  }
  if (!strain.empty()) {
    m.edge_strain_mean = std::accumulate(strain.begin(), strain.end(), 0.0) / double(strain.size());
    m.edge_strain_p95 = percentile(strain, 95);
  }
  m.flipped_faces = flipped_faces(F, rest.V, fitted);
  const RestGarment own = designed ? RestGarment() : rest_garment(rest);
  const RestGarment& d = designed ? *designed : own;
  m.flipped_faces_local = flipped_faces_local(F, rest.V, fitted, d);
  // Against the outer surface: an edge through buried triangles alone lies inside the body
  // (its ends count as inside above), counted apart.
  m.body_crossing_edges = crossing_edges(fitted, F, body_inside.bvh(), outer ? outer->triangle_skip() : nullptr,
                                         &m.body_crossing_edges_buried);
  m.self_crossing_edges_new = new_self_crossing_edges(garment_inside.bvh(), d);
  return m;
}

int flipped_faces(const MatX3i& F, const MatX3& before, const MatX3& after) {
  int count = 0;
  for (int f = 0; f < F.rows(); ++f) {
    const Vec3 a0 = before.row(F(f, 0)), b0 = before.row(F(f, 1)), c0 = before.row(F(f, 2));
    const Vec3 a1 = after.row(F(f, 0)), b1 = after.row(F(f, 1)), c1 = after.row(F(f, 2));
    count += (b0 - a0).cross(c0 - a0).dot((b1 - a1).cross(c1 - a1)) <= 0;
  }
  return count;
}

namespace {

// The k nearest of `points` to each of them (itself included), over a uniform grid of cells
// of about `spacing` * sqrt(k) (points spread over a surface: about k a cell).
std::vector<int> nearest_neighbours(const MatX3& points, int k, double spacing) {
  const int n = int(points.rows());
  k = std::min(k, n);
  const Vec3 lo = points.colwise().minCoeff(), hi = points.colwise().maxCoeff();
  const Vec3 size = hi - lo;
  double cell = std::max(spacing * std::sqrt(double(k)), 1e-9 * (size.norm() + 1e-9));
  // At most about 4 cells a point, however the points lie.
  while (((size / cell).array() + 1).prod() > 4.0 * n + 64) cell *= 1.5;
  const Eigen::Vector3i dims = ((size / cell).array().floor().cast<int>() + 1);
  auto cell_of = [&](const Vec3& p) -> Eigen::Vector3i {
    Eigen::Vector3i c = ((p - lo) / cell).array().floor().cast<int>();
    return c.cwiseMax(0).cwiseMin(dims - Eigen::Vector3i::Ones());
  };
  auto key = [&](const Eigen::Vector3i& c) { return (size_t(c[2]) * dims[1] + c[1]) * dims[0] + c[0]; };
  std::vector<int> start(size_t(dims.prod()) + 1, 0), items(n);
  for (int i = 0; i < n; ++i) ++start[key(cell_of(points.row(i))) + 1];
  for (size_t c = 1; c < start.size(); ++c) start[c] += start[c - 1];
  std::vector<int> fill(start.begin(), start.end() - 1);
  for (int i = 0; i < n; ++i) items[fill[key(cell_of(points.row(i)))]++] = i;
  std::vector<int> out(size_t(n) * k);
  std::vector<std::pair<double, int>> found;
  for (int i = 0; i < n; ++i) {
    const Vec3 p = points.row(i);
    const Eigen::Vector3i c = cell_of(p);
    // Grow the searched cube of cells until it holds k points and no cell beyond it can be closer.
    for (int r = 1;; ++r) {
      found.clear();
      for (int z = std::max(0, c[2] - r); z <= std::min(dims[2] - 1, c[2] + r); ++z)
        for (int y = std::max(0, c[1] - r); y <= std::min(dims[1] - 1, c[1] + r); ++y)
          for (int x = std::max(0, c[0] - r); x <= std::min(dims[0] - 1, c[0] + r); ++x) {
            const size_t q = key({x, y, z});
            for (int s = start[q]; s < start[q + 1]; ++s)
              found.push_back({(points.row(items[s]) - p.transpose()).squaredNorm(), items[s]});
          }
      const bool whole = (c.array() - r <= 0).all() && (c.array() + r >= dims.array() - 1).all();
      if (int(found.size()) < k && !whole) continue;
      // The k nearest, in any order, with the k-th at k - 1.
      std::nth_element(found.begin(), found.begin() + (k - 1), found.end());
      if (whole || found[size_t(k) - 1].first <= double(r) * cell * double(r) * cell) break;
    }
    for (int j = 0; j < k; ++j) out[size_t(i) * k + j] = found[size_t(j)].second;
  }
  return out;
}

}  // namespace

namespace {

// Centres and (area-weighted) normals of the faces of (V, F).
void face_frames(const MatX3i& F, const MatX3& V, MatX3& centre, MatX3& normal) {
  const int nf = int(F.rows());
  centre.resize(nf, 3);
  normal.resize(nf, 3);
  for (int f = 0; f < nf; ++f) {
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    centre.row(f) = (a + b + c) / 3;
    normal.row(f) = (b - a).cross(c - a);
  }
}

// Each face's k nearest faces (by centre), itself included.
std::vector<int> face_neighbours(const MatX3i& F, const MatX3& V, int k) {
  MatX3 c, n;
  face_frames(F, V, c, n);
  const int nf = int(F.rows());
  double area = 0;
  for (int f = 0; f < nf; ++f) area += 0.5 * n.row(f).norm();
  return nearest_neighbours(c, std::min(k, nf), std::sqrt(area / std::max(1, nf)));
}

std::vector<std::pair<int, int>> edges_of(const std::vector<EdgeCrossing>& crossings) {
  std::vector<std::pair<int, int>> e;
  for (const auto& c : crossings) e.push_back({c.a, c.b});
  std::sort(e.begin(), e.end());
  e.erase(std::unique(e.begin(), e.end()), e.end());
  return e;
}

}  // namespace

RestGarment rest_garment(const TriMesh& rest, int k) {
  RestGarment r;
  r.k = std::min(k, int(rest.F.rows()));
  if (r.k > 0) r.face_neighbours = face_neighbours(rest.F, rest.V, r.k);
  r.crossing_edges = edges_of(self_crossings(TriangleBvh(rest)));
  return r;
}

int flipped_faces_local(const MatX3i& F, const MatX3& before, const MatX3& after, int k) {
  RestGarment d;
  d.k = std::min(k, int(F.rows()));
  if (d.k == 0) return 0;
  d.face_neighbours = face_neighbours(F, before, d.k);
  return flipped_faces_local(F, before, after, d);
}

int flipped_faces_local(const MatX3i& F, const MatX3& before, const MatX3& after, const RestGarment& designed) {
  const int nf = int(F.rows()), k = designed.k;
  if (nf == 0 || k == 0) return 0;
  MatX3 c0, c1, n0, n1;
  face_frames(F, before, c0, n0);
  face_frames(F, after, c1, n1);
  const std::vector<int>& nb = designed.face_neighbours;
  int count = 0;
  for (int f = 0; f < nf; ++f) {
    Vec3 m0 = Vec3::Zero(), m1 = Vec3::Zero();
    for (int j = 0; j < k; ++j) {
      m0 += c0.row(nb[size_t(f) * k + j]).transpose();
      m1 += c1.row(nb[size_t(f) * k + j]).transpose();
    }
    m0 /= k;
    m1 /= k;
    Eigen::Matrix3d h = Eigen::Matrix3d::Zero();
    for (int j = 0; j < k; ++j) {
      const int g = nb[size_t(f) * k + j];
      h += (c0.row(g).transpose() - m0) * (c1.row(g).transpose() - m1).transpose();
    }
    // R = V diag(1, 1, d) U^T maps the rest neighbourhood onto the fitted one.
    const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
    Eigen::Matrix3d u = svd.matrixU();
    const double d = (svd.matrixV() * u.transpose()).determinant() < 0 ? -1 : 1;
    u.col(2) *= d;
    const Eigen::Matrix3d r = svd.matrixV() * u.transpose();
    count += (r * n0.row(f).transpose()).dot(n1.row(f).transpose()) <= 0;
  }
  return count;
}

int crossing_edges(const MatX3& V, const MatX3i& F, const TriangleBvh& other, const char* skip,
                   int* skipped_only) {
  const std::vector<Eigen::Vector2i> edges = mesh_edges(F);
  const MatX3& W = other.positions();
  const MatX3i& G = other.triangles();
  std::vector<int> near;
  int count = 0, only = 0;
  for (const auto& e : edges) {
    const Vec3 p = V.row(e[0]), q = V.row(e[1]);
    other.triangles_near(0.5 * (p + q), 0.5 * (q - p).norm(), near);
    bool crosses = false, crosses_skipped = false;
    for (int t : near) {
      const bool skipped = skip && skip[t];
      if (crosses || (skipped && crosses_skipped)) continue;
      double s;
      if (!segment_crosses_triangle(p, q, W.row(G(t, 0)), W.row(G(t, 1)), W.row(G(t, 2)), s)) continue;
      crosses |= !skipped;
      crosses_skipped |= skipped;
    }
    count += crosses;
    only += crosses_skipped && !crosses;
  }
  if (skipped_only) *skipped_only = only;
  return count;
}

int new_self_crossing_edges(const MatX3i& F, const MatX3& before, const TriangleBvh& after) {
  RestGarment d;
  d.crossing_edges = edges_of(self_crossings(TriangleBvh(TriMesh{before, F})));
  return new_self_crossing_edges(after, d);
}

int new_self_crossing_edges(const TriangleBvh& after, const RestGarment& designed) {
  const auto now = edges_of(self_crossings(after));
  std::vector<std::pair<int, int>> fresh;
  std::set_difference(now.begin(), now.end(), designed.crossing_edges.begin(), designed.crossing_edges.end(), std::back_inserter(fresh));
  return int(fresh.size());
}

}  // namespace gf
