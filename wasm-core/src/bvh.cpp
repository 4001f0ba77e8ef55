#include "bvh.h"

#include <algorithm>
#include <cmath>

#include "triangle_geometry.h"

namespace gf {

namespace {

constexpr int kLeafSize = 4;
constexpr int kBins = 16;
constexpr int kMaxSahDepth = 40;   // deeper than this, split at the median (bounds the depth)

double surface_area(const double* lo, const double* hi) {
  const double x = hi[0] - lo[0], y = hi[1] - lo[1], z = hi[2] - lo[2];
  return x * y + y * z + z * x;
}

// Closest point on the segment a-b; t is the parameter from a (0 for a zero-length segment).
double closest_on_segment(const Vec3& p, const Vec3& a, const Vec3& b, Vec3& q, double& t) {
  const Vec3 ab = b - a;
  const double l2 = ab.squaredNorm();
  t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  q = a + t * ab;
  return (p - q).squaredNorm();
}

Vec3 unit_direction(const Vec3& dir) {
  const double n = dir.norm();
  if (!(n > 0) || !std::isfinite(n))
    throw Error(Status::invalid_argument, "Ray direction must be finite and non-zero.");
  return dir / n;
}

Vec3 inverse_direction(const Vec3& d) {
  Vec3 inv;
  for (int k = 0; k < 3; ++k) inv[k] = 1.0 / (d[k] == 0 ? 1e-300 : d[k]);
  return inv;
}

}  // namespace

bool segment_crosses_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b,
                              const Vec3& c, double& t) {
  const double corners[9] = {a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]};
  Vec3 bary;
  return intersect_triangle(p, q - p, corners, t, bary) && t > 0 && t < 1 && bary.minCoeff() > 0;
}

namespace {

// Voronoi regions of the triangle (Ericson, Real-Time Collision Detection, 5.1.5). Inlined into
// the BVH's leaf loop, which is the hot path of every closest-point query.
#if defined(__GNUC__) || defined(__clang__)
__attribute__((always_inline))
#endif
inline double closest_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                                  Vec3& point, Vec3& bary) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) {
    point = a;
    bary = Vec3(1, 0, 0);
    return ap.squaredNorm();
  }
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) {
    point = b;
    bary = Vec3(0, 1, 0);
    return bp.squaredNorm();
  }
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) {
    const double den = d1 - d3;
    const double v = den > 0 ? d1 / den : 0.0;
    point = a + v * ab;
    bary = Vec3(1 - v, v, 0);
    return (p - point).squaredNorm();
  }
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) {
    point = c;
    bary = Vec3(0, 0, 1);
    return cp.squaredNorm();
  }
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) {
    const double den = d2 - d6;
    const double w = den > 0 ? d2 / den : 0.0;
    point = a + w * ac;
    bary = Vec3(1 - w, 0, w);
    return (p - point).squaredNorm();
  }
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
    const double den = (d4 - d3) + (d5 - d6);
    const double w = den > 0 ? (d4 - d3) / den : 0.0;
    point = b + w * (c - b);
    bary = Vec3(0, 1 - w, w);
    return (p - point).squaredNorm();
  }
  const double den = va + vb + vc;
  if (den > 1e-30 * ab.squaredNorm() * ac.squaredNorm() && den > 0) {
    const double v = vb / den, w = vc / den;
    point = a + v * ab + w * ac;
    bary = Vec3(1 - v - w, v, w);
    return (p - point).squaredNorm();
  }
  // Zero-area triangle (rounding put p in no region): the nearest of its three edges.
  Vec3 q;
  double t;
  double best = closest_on_segment(p, a, b, q, t);
  point = q;
  bary = Vec3(1 - t, t, 0);
  double d = closest_on_segment(p, b, c, q, t);
  if (d < best) {
    best = d;
    point = q;
    bary = Vec3(0, 1 - t, t);
  }
  d = closest_on_segment(p, c, a, q, t);
  if (d < best) {
    best = d;
    point = q;
    bary = Vec3(t, 0, 1 - t);
  }
  return best;
}

}  // namespace

double closest_point_on_triangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c,
                                 Vec3& point, Vec3& bary) {
  return closest_on_triangle(p, a, b, c, point, bary);
}

// ---------------------------------------------------------------------------------------------
// TriangleBvh

namespace {

float round_down(double x) {
  float f = float(x);
  return double(f) > x ? std::nextafter(f, -std::numeric_limits<float>::infinity()) : f;
}
float round_up(double x) {
  float f = float(x);
  return double(f) < x ? std::nextafter(f, std::numeric_limits<float>::infinity()) : f;
}

// What the builder moves around: a triangle's centroid and bounds (float is enough to split).
struct BuildRef {
  float c[3], lo[3], hi[3];
  int id, bin;
};

template <class N>
double node_distance2(const N& n, const Vec3& p) {
  double d2 = 0;
  for (int k = 0; k < 3; ++k) {
    const double e = std::max(0.0, std::max(double(n.lo[k]) - p[k], p[k] - double(n.hi[k])));
    d2 += e * e;
  }
  return d2;
}

// Slab test of origin + t dir (inv_dir = 1/dir) against a node box, clipped to [t0, t1].
template <class N>
bool node_line(const N& n, const Vec3& o, const Vec3& inv_dir, double t0, double t1,
               double& t_enter) {
  for (int k = 0; k < 3; ++k) {
    double a = (double(n.lo[k]) - o[k]) * inv_dir[k], c = (double(n.hi[k]) - o[k]) * inv_dir[k];
    if (a > c) std::swap(a, c);
    t0 = std::max(t0, a);
    t1 = std::min(t1, c);
    if (t0 > t1) return false;
  }
  t_enter = t0;
  return true;
}

}  // namespace

TriangleBvh::TriangleBvh(const TriMesh& mesh) : V_(mesh.V), F_(mesh.F) {
  const int nv = int(V_.rows()), n = int(F_.rows());
  if (!V_.allFinite())
    throw Error(Status::invalid_argument, "Mesh positions contain NaN or infinite values.");
  for (int f = 0; f < n; ++f)
    for (int k = 0; k < 3; ++k)
      if (F_(f, k) < 0 || F_(f, k) >= nv)
        throw Error(Status::invalid_argument, "Mesh face refers to a vertex index out of range.");
  if (n == 0) return;

  std::vector<BuildRef> refs(n);
  for (int f = 0; f < n; ++f) {
    BuildRef& r = refs[f];
    r.id = f;
    for (int k = 0; k < 3; ++k) {
      const double a = V_(F_(f, 0), k), b = V_(F_(f, 1), k), c = V_(F_(f, 2), k);
      r.c[k] = float((a + b + c) / 3.0);
      r.lo[k] = float(std::min(a, std::min(b, c)));
      r.hi[k] = float(std::max(a, std::max(b, c)));
    }
  }
  nodes_.reserve(2 * size_t(n / 2 + 1));
  nodes_.push_back(Node{{0, 0, 0}, 0, {0, 0, 0}, n});

  struct Task {
    int node, depth;
  };
  std::vector<Task> tasks{{0, 0}};
  while (!tasks.empty()) {
    const Task task = tasks.back();
    tasks.pop_back();
    const int first = nodes_[task.node].index, count = nodes_[task.node].count;
    if (count <= kLeafSize) continue;
    BuildRef* begin = refs.data() + first;
    BuildRef* end = begin + count;

    float clo[3] = {1e30f, 1e30f, 1e30f}, chi[3] = {-1e30f, -1e30f, -1e30f};
    for (const BuildRef* r = begin; r != end; ++r)
      for (int k = 0; k < 3; ++k) {
        clo[k] = std::min(clo[k], r->c[k]);
        chi[k] = std::max(chi[k], r->c[k]);
      }
    int axis = 0;
    for (int k = 1; k < 3; ++k)
      if (chi[k] - clo[k] > chi[axis] - clo[axis]) axis = k;
    const float extent = chi[axis] - clo[axis];

    BuildRef* split = nullptr;
    if (extent > 0 && task.depth < kMaxSahDepth && count > 3 * kLeafSize) {
      // Binned surface area heuristic along the widest centroid axis.
      int bin_count[kBins] = {0};
      float blo[kBins][3], bhi[kBins][3];
      for (int b = 0; b < kBins; ++b)
        for (int k = 0; k < 3; ++k) {
          blo[b][k] = 1e30f;
          bhi[b][k] = -1e30f;
        }
      // Fewer bins for small nodes: most nodes are small, and their sweeps would dominate.
      const int bins = count < 64 ? kBins / 2 : kBins;
      const float scale = bins / extent, origin = clo[axis];
      auto bin_of = [&](const BuildRef& r) {
        return std::min(bins - 1, std::max(0, int((r.c[axis] - origin) * scale)));
      };
      for (BuildRef* r = begin; r != end; ++r) {
        const int b = r->bin = bin_of(*r);
        ++bin_count[b];
        for (int k = 0; k < 3; ++k) {
          blo[b][k] = std::min(blo[b][k], r->lo[k]);
          bhi[b][k] = std::max(bhi[b][k], r->hi[k]);
        }
      }
      double right_cost[kBins] = {0};
      double lo[3] = {1e30, 1e30, 1e30}, hi[3] = {-1e30, -1e30, -1e30};
      int cnt = 0;
      for (int b = bins - 1; b > 0; --b) {
        cnt += bin_count[b];
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(lo[k], double(blo[b][k]));
          hi[k] = std::max(hi[k], double(bhi[b][k]));
        }
        right_cost[b] = cnt ? cnt * surface_area(lo, hi) : 0.0;
      }
      for (int k = 0; k < 3; ++k) {
        lo[k] = 1e30;
        hi[k] = -1e30;
      }
      cnt = 0;
      int best_split = -1;
      double best_cost = std::numeric_limits<double>::infinity();
      for (int b = 0; b < bins - 1; ++b) {
        cnt += bin_count[b];
        for (int k = 0; k < 3; ++k) {
          lo[k] = std::min(lo[k], double(blo[b][k]));
          hi[k] = std::max(hi[k], double(bhi[b][k]));
        }
        if (cnt == 0 || cnt == count) continue;
        const double cost = cnt * surface_area(lo, hi) + right_cost[b + 1];
        if (cost < best_cost) {
          best_cost = cost;
          best_split = b;
        }
      }
      if (best_split >= 0)
        split = std::partition(begin, end, [&](const BuildRef& r) { return r.bin <= best_split; });
      if (split == begin || split == end) split = nullptr;
    }
    if (!split) {
      // Small node, coincident centroids, or too deep: an even split (keeps the depth
      // logarithmic; SAH gains little this close to the leaves).
      split = begin + count / 2;
      std::nth_element(begin, split, end, [axis](const BuildRef& a, const BuildRef& b) {
        return a.c[axis] < b.c[axis];
      });
    }
    const int mid = int(split - refs.data());
    const int left = int(nodes_.size());
    nodes_.push_back(Node{{0, 0, 0}, first, {0, 0, 0}, mid - first});
    nodes_.push_back(Node{{0, 0, 0}, mid, {0, 0, 0}, first + count - mid});
    nodes_[task.node].index = left;
    nodes_[task.node].count = 0;
    tasks.push_back({left, task.depth + 1});
    tasks.push_back({left + 1, task.depth + 1});
  }
  order_.resize(n);
  for (int i = 0; i < n; ++i) order_[i] = refs[i].id;
  update_boxes();
}

void TriangleBvh::update_boxes() {
  const int n = int(F_.rows());
  corners_.resize(9 * size_t(n));
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) corners_[9 * size_t(i) + 3 * j + k] = V_(F_(order_[i], j), k);
  // Children are stored after their parent: one backward sweep merges bottom-up.
  for (int i = int(nodes_.size()) - 1; i >= 0; --i) {
    Node& node = nodes_[i];
    if (node.leaf()) {
      double lo[3] = {1e300, 1e300, 1e300}, hi[3] = {-1e300, -1e300, -1e300};
      for (int t = node.index; t < node.index + node.count; ++t)
        for (int j = 0; j < 3; ++j)
          for (int k = 0; k < 3; ++k) {
            const double x = corners_[9 * size_t(t) + 3 * j + k];
            lo[k] = std::min(lo[k], x);
            hi[k] = std::max(hi[k], x);
          }
      for (int k = 0; k < 3; ++k) {
        node.lo[k] = round_down(lo[k]);
        node.hi[k] = round_up(hi[k]);
      }
    } else {
      const Node& l = nodes_[node.index];
      const Node& r = nodes_[node.index + 1];
      for (int k = 0; k < 3; ++k) {
        node.lo[k] = std::min(l.lo[k], r.lo[k]);
        node.hi[k] = std::max(l.hi[k], r.hi[k]);
      }
    }
  }
  scale_ = 1;
  if (!nodes_.empty()) {
    const Vec3 diag(double(nodes_[0].hi[0]) - nodes_[0].lo[0], double(nodes_[0].hi[1]) - nodes_[0].lo[1],
                    double(nodes_[0].hi[2]) - nodes_[0].lo[2]);
    scale_ = std::max(diag.norm(), 1e-300);
  }
}

void TriangleBvh::refit(const MatX3& V) {
  if (V.rows() != V_.rows())
    throw Error(Status::invalid_argument, "refit() needs the same number of vertices as the BVH.");
  if (!V.allFinite())
    throw Error(Status::invalid_argument, "Mesh positions contain NaN or infinite values.");
  V_ = V;
  update_boxes();
}

bool TriangleBvh::empty() const { return nodes_.empty(); }

ClosestPoint TriangleBvh::closest(const Vec3& p, double max_distance, const char* skip) const {
  ClosestPoint result;
  if (nodes_.empty() || !p.allFinite() || !(max_distance >= 0)) return result;
  // Strict comparisons against a bound just above max_distance^2 keep max_distance inclusive.
  double best = std::nextafter(max_distance * max_distance, std::numeric_limits<double>::infinity());
  int best_index = -1;
  Vec3 best_point = Vec3::Zero(), best_bary = Vec3::Zero(), q, bary;

  struct Entry {
    double d2;
    int node;
  };
  Entry stack[kStackSize];
  int sp = 0;
  int current = 0;
  if (!(node_distance2(nodes_[0], p) < best)) return result;
  for (;;) {
    const Node& node = nodes_[current];
    if (node.leaf()) {
      for (int t = node.index; t < node.index + node.count; ++t) {
        if (skip && skip[order_[t]]) continue;
        const double* c = &corners_[9 * size_t(t)];
        const double d2 = closest_on_triangle(p, Map3(c), Map3(c + 3), Map3(c + 6), q, bary);
        if (d2 < best) {
          best = d2;
          best_index = t;
          best_point = q;
          best_bary = bary;
        }
      }
    } else {
      // Descend into the nearer child at once (it tightens the bound first); keep the other.
      const double dl = node_distance2(nodes_[node.index], p);
      const double dr = node_distance2(nodes_[node.index + 1], p);
      const bool left_first = dl <= dr;
      const double near_d2 = left_first ? dl : dr, far_d2 = left_first ? dr : dl;
      if (far_d2 < best) stack[sp++] = {far_d2, node.index + (left_first ? 1 : 0)};
      if (near_d2 < best) {
        current = node.index + (left_first ? 0 : 1);
        continue;
      }
    }
    // Next kept node that can still hold something nearer.
    while (sp > 0 && !(stack[sp - 1].d2 < best)) --sp;
    if (sp == 0) break;
    current = stack[--sp].node;
  }
  if (best_index < 0) return result;
  result.triangle = order_[best_index];
  result.point = best_point;
  result.bary = best_bary;
  result.distance = std::sqrt(best);
  return result;
}

RayHit TriangleBvh::raycast(const Vec3& origin, const Vec3& dir, double t_max) const {
  RayHit hit;
  if (nodes_.empty() || !origin.allFinite()) return hit;
  const Vec3 d = unit_direction(dir), inv = inverse_direction(d);
  double best = t_max;
  int best_index = -1;
  Vec3 best_bary = Vec3::Zero();
  struct Entry {
    double t;
    int node;
  };
  Entry stack[kStackSize];
  int sp = 0;
  double t_enter;
  if (!node_line(nodes_[0], origin, inv, 0, best, t_enter)) return hit;
  stack[sp++] = {t_enter, 0};
  while (sp > 0) {
    const Entry e = stack[--sp];
    if (e.t > best) continue;
    const Node& node = nodes_[e.node];
    if (node.leaf()) {
      for (int i = node.index; i < node.index + node.count; ++i) {
        double t;
        Vec3 bary;
        if (intersect_triangle(origin, d, &corners_[9 * size_t(i)], t, bary) && t >= 0 &&
            t <= best && (best_index < 0 || t < best)) {
          best = t;
          best_index = i;
          best_bary = bary;
        }
      }
      continue;
    }
    double tl, tr;
    const int l = node.index, r = node.index + 1;
    const bool hl = node_line(nodes_[l], origin, inv, 0, best, tl);
    const bool hr = node_line(nodes_[r], origin, inv, 0, best, tr);
    if (hl && hr) {
      const bool left_first = tl <= tr;
      stack[sp++] = left_first ? Entry{tr, r} : Entry{tl, l};
      stack[sp++] = left_first ? Entry{tl, l} : Entry{tr, r};
    } else if (hl) {
      stack[sp++] = {tl, l};
    } else if (hr) {
      stack[sp++] = {tr, r};
    }
  }
  if (best_index < 0) return hit;
  hit.triangle = order_[best_index];
  hit.t = best;
  hit.bary = best_bary;
  return hit;
}

void TriangleBvh::line_hits(const Vec3& origin, const Vec3& dir, std::vector<RayHit>& hits) const {
  hits.clear();
  if (nodes_.empty() || !origin.allFinite()) return;
  const Vec3 d = unit_direction(dir), inv = inverse_direction(d);
  const double inf = std::numeric_limits<double>::infinity();
  int stack[kStackSize];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node& node = nodes_[stack[--sp]];
    double t_enter;
    if (!node_line(node, origin, inv, -inf, inf, t_enter)) continue;
    if (!node.leaf()) {
      stack[sp++] = node.index + 1;
      stack[sp++] = node.index;
      continue;
    }
    for (int i = node.index; i < node.index + node.count; ++i) {
      RayHit h;
      if (intersect_triangle(origin, d, &corners_[9 * size_t(i)], h.t, h.bary)) {
        h.triangle = order_[i];
        hits.push_back(h);
      }
    }
  }
  std::sort(hits.begin(), hits.end(), [](const RayHit& a, const RayHit& b) {
    return a.t != b.t ? a.t < b.t : a.triangle < b.triangle;
  });
  // A crossing through a shared edge or vertex is found in each triangle around it.
  const double tol = 1e-9 * scale_;
  size_t kept = 0;
  for (size_t i = 0; i < hits.size(); ++i)
    if (kept == 0 || hits[i].t - hits[kept - 1].t > tol) hits[kept++] = hits[i];
  hits.resize(kept);
}

void TriangleBvh::triangles_near(const Vec3& p, double radius, std::vector<int>& out) const {
  out.clear();
  if (nodes_.empty() || !p.allFinite() || !(radius >= 0)) return;
  const double r2 = radius * radius;
  int stack[kStackSize];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node& node = nodes_[stack[--sp]];
    if (node_distance2(node, p) > r2) continue;
    if (!node.leaf()) {
      stack[sp++] = node.index + 1;
      stack[sp++] = node.index;
      continue;
    }
    for (int i = node.index; i < node.index + node.count; ++i) {
      const double* c = &corners_[9 * size_t(i)];
      double d2 = 0;
      for (int k = 0; k < 3; ++k) {
        const double lo = std::min(c[k], std::min(c[3 + k], c[6 + k]));
        const double hi = std::max(c[k], std::max(c[3 + k], c[6 + k]));
        const double e = std::max(0.0, std::max(lo - p[k], p[k] - hi));
        d2 += e * e;
      }
      if (d2 <= r2) out.push_back(order_[i]);
    }
  }
}

void TriangleBvh::triangle_bounds(std::vector<float>& lo, std::vector<float>& hi) const {
  const size_t n = order_.size();
  lo.resize(3 * n);
  hi.resize(3 * n);
  for (size_t i = 0; i < n; ++i) {
    const double* c = &corners_[9 * i];
    for (int k = 0; k < 3; ++k) {
      lo[3 * i + k] = round_down(std::min(c[k], std::min(c[3 + k], c[6 + k])));
      hi[3 * i + k] = round_up(std::max(c[k], std::max(c[3 + k], c[6 + k])));
    }
  }
}

void TriangleBvh::overlapping_pairs(std::vector<std::pair<int, int>>& out, const char* moved) const {
  out.clear();
  if (nodes_.empty()) return;
  // Nodes holding a flagged triangle (children come after their parent: one backward sweep).
  std::vector<char> live;
  if (moved) {
    live.assign(nodes_.size(), 0);
    for (int i = int(nodes_.size()) - 1; i >= 0; --i) {
      const Node& node = nodes_[i];
      if (node.leaf()) {
        for (int t = node.index; t < node.index + node.count && !live[i]; ++t) live[i] = moved[order_[t]];
      } else {
        live[i] = live[node.index] || live[node.index + 1];
      }
    }
  }
  std::vector<float> lo, hi;
  triangle_bounds(lo, hi);
  visit_overlapping_leaves(moved ? live.data() : nullptr, [&](int i, int j) {
    for (int k = 0; k < 3; ++k)
      if (lo[3 * j + k] > hi[3 * i + k] || hi[3 * j + k] < lo[3 * i + k]) return;
    const int ti = order_[i], tj = order_[j];
    if (moved && !moved[ti] && !moved[tj]) return;
    for (int p = 0; p < 3; ++p)
      for (int q = 0; q < 3; ++q)
        if (F_(ti, p) == F_(tj, q)) return;
    out.emplace_back(std::min(ti, tj), std::max(ti, tj));
  });
}

}  // namespace gf
