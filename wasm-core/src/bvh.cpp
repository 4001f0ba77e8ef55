#include "bvh.h"

#include <algorithm>
#include <cmath>

namespace gf {

namespace {

constexpr int kLeafSize = 4;
constexpr int kBins = 16;
constexpr int kMaxSahDepth = 40;   // deeper than this, split at the median (bounds the depth)
constexpr int kStackSize = 256;    // > kMaxSahDepth + log2(INT_MAX) + 2
constexpr double kPi = 3.14159265358979323846;

using Map3 = Eigen::Map<const Vec3>;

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

// Möller–Trumbore with a small tolerance on the barycentrics, so that a line through a shared
// edge cannot slip between its two triangles (duplicates are merged by the caller).
bool intersect_triangle(const Vec3& o, const Vec3& d, const double* c, double& t, Vec3& bary) {
  const Map3 a(c), b(c + 3), cc(c + 6);
  const Vec3 e1 = b - a, e2 = cc - a;
  const Vec3 pv = d.cross(e2);
  const double det = e1.dot(pv);
  // Parallel line or zero-area triangle: no transversal intersection.
  if (!(std::abs(det) > 1e-14 * e1.norm() * e2.norm())) return false;
  const double inv = 1.0 / det;
  const Vec3 tv = o - a;
  const double u = tv.dot(pv) * inv;
  constexpr double eps = 1e-10;
  if (u < -eps || u > 1 + eps) return false;
  const Vec3 qv = tv.cross(e1);
  const double v = d.dot(qv) * inv;
  if (v < -eps || u + v > 1 + eps) return false;
  t = e2.dot(qv) * inv;
  bary = Vec3(1 - u - v, u, v).cwiseMax(0.0);
  bary /= bary.sum();
  return true;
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

// Signed solid angle of triangle (a, b, c) seen from q, positive from behind (Van Oosterom &
// Strackee 1983); the winding number is the sum over triangles divided by 4 pi.
double solid_angle(const Vec3& q, const double* c) {
  const Vec3 a = Map3(c) - q, b = Map3(c + 3) - q, d = Map3(c + 6) - q;
  const double la = a.norm(), lb = b.norm(), ld = d.norm();
  const double num = a.dot(b.cross(d));
  const double den = la * lb * ld + a.dot(b) * ld + b.dot(d) * la + d.dot(a) * lb;
  if (num == 0 && den <= 0) return 0;   // q on the triangle's plane, outside or on it
  return 2 * std::atan2(num, den);
}

// Whether two triangles (9 coordinates each) cross: one's edge passes through the other.
// Coplanar touching is not a crossing. corner_t / corner_u: the corner each has at a vertex the
// two share (-1 if none); crossings at that corner do not count.
bool triangles_intersect(const double* t, const double* u, int corner_t, int corner_u) {
  const Map3 a(t), b(t + 3), c(t + 6), d(u), e(u + 3), f(u + 6);
  // Cheap rejection: one triangle strictly on one side of the other's plane (the shared corner,
  // on the plane up to rounding, is left out).
  const Vec3 n1 = (b - a).cross(c - a), n2 = (e - d).cross(f - d);
  const double s[3] = {n1.dot(d - a), n1.dot(e - a), n1.dot(f - a)};
  const double r[3] = {n2.dot(a - d), n2.dot(b - d), n2.dot(c - d)};
  auto one_side = [](const double* x, int skip) {
    bool pos = true, neg = true;
    for (int k = 0; k < 3; ++k) {
      if (k == skip) continue;
      pos &= x[k] > 0;
      neg &= x[k] < 0;
    }
    return pos || neg;
  };
  if (one_side(s, corner_u) || one_side(r, corner_t)) return false;
  const bool shared = corner_t >= 0;
  double x;
  Vec3 bary;
  const double lo = shared ? 1e-6 : 0.0, hi = 1 - lo;
  for (int k = 0; k < 3; ++k) {
    const Vec3 p = Map3(t + 3 * k), q = Map3(t + 3 * ((k + 1) % 3));
    if (intersect_triangle(p, q - p, u, x, bary) && x >= lo && x <= hi &&
        !(shared && bary.maxCoeff() > hi))
      return true;
    const Vec3 v = Map3(u + 3 * k), w = Map3(u + 3 * ((k + 1) % 3));
    if (intersect_triangle(v, w - v, t, x, bary) && x >= lo && x <= hi &&
        !(shared && bary.maxCoeff() > hi))
      return true;
  }
  return false;
}

}  // namespace

bool segment_crosses_triangle(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b,
                              const Vec3& c, double& t) {
  const double corners[9] = {a[0], a[1], a[2], b[0], b[1], b[2], c[0], c[1], c[2]};
  Vec3 bary;
  return intersect_triangle(p, q - p, corners, t, bary) && t > 0 && t < 1 && bary.minCoeff() > 0;
}

namespace {

template <class N>
Vec3 box_centre(const N& n) {
  return 0.5 * Vec3(double(n.lo[0]) + n.hi[0], double(n.lo[1]) + n.hi[1], double(n.lo[2]) + n.hi[2]);
}

}  // namespace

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

template <class Visit>
void TriangleBvh::visit_overlapping_leaves(const char* live, Visit visit) const {
  auto overlap = [](const Node& x, const Node& y) {
    for (int k = 0; k < 3; ++k)
      if (x.lo[k] > y.hi[k] || y.lo[k] > x.hi[k]) return false;
    return true;
  };
  // Node pairs to visit; (a, a) stands for the pairs within a.
  std::vector<std::pair<int, int>> stack{{0, 0}};
  while (!stack.empty()) {
    const auto [u, v] = stack.back();
    stack.pop_back();
    if (live && !live[u] && !live[v]) continue;
    const Node& x = nodes_[u];
    const Node& y = nodes_[v];
    if (u == v) {
      if (x.leaf()) {
        for (int i = x.index; i < x.index + x.count; ++i)
          for (int j = i + 1; j < x.index + x.count; ++j) visit(i, j);
      } else {
        stack.push_back({x.index, x.index});
        stack.push_back({x.index + 1, x.index + 1});
        stack.push_back({x.index, x.index + 1});
      }
      continue;
    }
    if (!overlap(x, y)) continue;
    if (x.leaf() && y.leaf()) {
      for (int i = x.index; i < x.index + x.count; ++i)
        for (int j = y.index; j < y.index + y.count; ++j) visit(i, j);
    } else if (!x.leaf() && (y.leaf() || u < v)) {   // descend one side (a parent first)
      stack.push_back({x.index, v});
      stack.push_back({x.index + 1, v});
    } else {
      stack.push_back({u, y.index});
      stack.push_back({u, y.index + 1});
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

// ---------------------------------------------------------------------------------------------
// InsideTest

InsideTest::InsideTest(const TriMesh& mesh) : bvh_(mesh) {
  const MatX3& V = bvh_.positions();
  const MatX3i& F = bvh_.triangles();
  const int nf = int(F.rows()), nv = int(V.rows());

  // Face normals and angle-weighted vertex pseudo-normals (Baerentzen & Aanaes 2005).
  face_normal_.setZero(nf, 3);
  vertex_pseudo_normal_.setZero(nv, 3);
  for (int f = 0; f < nf; ++f) {
    const Vec3 a = V.row(F(f, 0)), b = V.row(F(f, 1)), c = V.row(F(f, 2));
    const Vec3 n = (b - a).cross(c - a);
    const double len = n.norm();
    if (!(len > 0)) continue;   // zero-area face: contributes nothing
    const Vec3 u = n / len;
    face_normal_.row(f) = u;
    for (int k = 0; k < 3; ++k) {
      const Vec3 p = V.row(F(f, k));
      const Vec3 e1 = Vec3(V.row(F(f, (k + 1) % 3))) - p, e2 = Vec3(V.row(F(f, (k + 2) % 3))) - p;
      const double angle = std::atan2(e1.cross(e2).norm(), e1.dot(e2));
      vertex_pseudo_normal_.row(F(f, k)) += angle * u;
    }
  }

  // Edges: watertight when every undirected edge has one half-edge each way, and no more.
  // Half-edges are bucketed by their smaller vertex (counting sort), then matched in-bucket.
  std::vector<int> bucket_start(nv + 1, 0);
  for (int f = 0; f < nf; ++f)
    for (int k = 0; k < 3; ++k) ++bucket_start[std::min(F(f, k), F(f, (k + 1) % 3)) + 1];
  for (int v = 0; v < nv; ++v) bucket_start[v + 1] += bucket_start[v];
  std::vector<int> half_edges(3 * size_t(nf));   // 3 f + k
  {
    std::vector<int> fill(bucket_start.begin(), bucket_start.end() - 1);
    for (int f = 0; f < nf; ++f)
      for (int k = 0; k < 3; ++k)
        half_edges[fill[std::min(F(f, k), F(f, (k + 1) % 3))]++] = 3 * f + k;
  }
  edge_pseudo_normal_.setZero(3 * nf, 3);
  watertight_ = nf > 0;
  std::vector<int> neighbour(3 * size_t(nf), -1);   // face across half-edge 3 f + k
  std::vector<int> group;
  for (int v = 0; v < nv; ++v) {
    const int b0 = bucket_start[v], b1 = bucket_start[v + 1];
    for (int i = b0; i < b1; ++i) {
      const int hi = half_edges[i];
      const int other = std::max(F(hi / 3, hi % 3), F(hi / 3, (hi % 3 + 1) % 3));
      bool seen = false;   // handled with an earlier half-edge of the same edge
      for (int j = b0; j < i && !seen; ++j) {
        const int hj = half_edges[j];
        seen = std::max(F(hj / 3, hj % 3), F(hj / 3, (hj % 3 + 1) % 3)) == other;
      }
      if (seen) continue;
      group.clear();
      Vec3 sum = Vec3::Zero();
      int forward = 0;
      for (int j = i; j < b1; ++j) {
        const int hj = half_edges[j], fj = hj / 3, kj = hj % 3;
        const int a = F(fj, kj), c = F(fj, (kj + 1) % 3);
        if (std::max(a, c) != other) continue;
        group.push_back(hj);
        sum += face_normal_.row(fj).transpose();
        forward += a < c;
      }
      // Two faces using the edge in opposite directions; a repeated vertex is never closed.
      if (group.size() != 2 || forward != 1 || other == v) watertight_ = false;
      for (int h : group) edge_pseudo_normal_.row(h) = sum;
      if (group.size() == 2) {
        neighbour[group[0]] = group[1] / 3;
        neighbour[group[1]] = group[0] / 3;
      }
    }
  }

  // Far-field data of each BVH node for the hierarchical winding number (Barill et al. 2018).
  const auto& nodes = bvh_.nodes_;
  const auto& corners = bvh_.corners_;
  winding_nodes_.resize(nodes.size());
  std::vector<double> area(nodes.size(), 0.0);
  for (int i = int(nodes.size()) - 1; i >= 0; --i) {
    const auto& node = nodes[i];
    WindingNode& w = winding_nodes_[i];
    w.normal.setZero();
    w.moment.setZero();
    if (node.leaf()) {
      Vec3 weighted = Vec3::Zero();
      for (int t = node.index; t < node.index + node.count; ++t) {
        const double* c = &corners[9 * size_t(t)];
        const Vec3 an = 0.5 * (Map3(c + 3) - Map3(c)).cross(Map3(c + 6) - Map3(c));
        const double a = an.norm();
        w.normal += an;
        weighted += a * (Map3(c) + Map3(c + 3) + Map3(c + 6)) / 3.0;
        area[i] += a;
      }
      w.centre = area[i] > 0 ? Vec3(weighted / area[i]) : box_centre(node);
      for (int t = node.index; t < node.index + node.count; ++t) {
        const double* c = &corners[9 * size_t(t)];
        const Vec3 an = 0.5 * (Map3(c + 3) - Map3(c)).cross(Map3(c + 6) - Map3(c));
        const Vec3 centroid = (Map3(c) + Map3(c + 3) + Map3(c + 6)) / 3.0;
        w.moment += (centroid - w.centre) * an.transpose();
        for (int j = 0; j < 3; ++j) w.radius = std::max(w.radius, (Map3(c + 3 * j) - w.centre).norm());
      }
    } else {
      const int li = node.index, ri = node.index + 1;
      const WindingNode& l = winding_nodes_[li];
      const WindingNode& r = winding_nodes_[ri];
      area[i] = area[li] + area[ri];
      w.normal = l.normal + r.normal;
      w.centre = area[i] > 0 ? Vec3((area[li] * l.centre + area[ri] * r.centre) / area[i])
                             : box_centre(node);
      w.moment = l.moment + (l.centre - w.centre) * l.normal.transpose() + r.moment +
                 (r.centre - w.centre) * r.normal.transpose();
      w.radius = std::max((l.centre - w.centre).norm() + l.radius,
                          (r.centre - w.centre).norm() + r.radius);
    }
  }
  buried_.assign(nf, 0);
  if (watertight_) find_buried(neighbour);
}

ClosestPoint InsideTest::closest_exposed(const Vec3& p, double max_distance) const {
  // All buried: nothing is exposed to prefer.
  if (buried_count_ == 0 || buried_count_ == int(buried_.size()))
    return bvh_.closest(p, max_distance);
  return bvh_.closest(p, max_distance, buried_.data());
}

ClosestPoint InsideTest::way_out(const Vec3& p, const ClosestPoint& closest) const {
  if (closest.triangle < 0 || !buried(closest.triangle)) return closest;
  const ClosestPoint exposed = closest_exposed(p);
  return exposed.triangle >= 0 ? exposed : closest;
}

// A watertight mesh that intersects itself (MakeHuman's toes and armpits, a seated body's thighs
// and belly) has sheets inside other parts. The pseudo-normal of such a buried sheet says
// "outside" for points that are inside the other part, so those points need the winding number.
// Intersecting triangles cut each sheet into regions that are wholly buried or wholly exposed;
// one winding number per region, just off its surface at the triangle farthest from any cut,
// tells which.
void InsideTest::find_buried(const std::vector<int>& neighbour) {
  const auto& corners = bvh_.corners_;
  const auto& order = bvh_.order_;
  const MatX3i& F = bvh_.F_;
  const int nf = int(F.rows());
  std::vector<char> cut(nf, 0);
  // Candidate pairs by a simultaneous descent of the hierarchy against itself.
  // Per triangle in leaf order: unit normal (as float) and bounds, for cheap rejections.
  std::vector<float> unit(3 * size_t(nf)), tlo, thi;
  bvh_.triangle_bounds(tlo, thi);
  for (int i = 0; i < nf; ++i) {
    const Vec3 n = face_normal_.row(order[i]);
    for (int k = 0; k < 3; ++k) unit[3 * i + k] = float(n[k]);
  }
  auto test_pair = [&](int i, int j) {
    // Neighbours on one smooth sheet (normals within 25 degrees) are not two parts crossing:
    // interpenetrating parts meet at a crease, facing each other. This skips most candidates.
    const float* ni = &unit[3 * i];
    const float* nj = &unit[3 * j];
    if (ni[0] * nj[0] + ni[1] * nj[1] + ni[2] * nj[2] > 0.9f) return;
    for (int k = 0; k < 3; ++k)
      if (tlo[3 * j + k] > thi[3 * i + k] || thi[3 * j + k] < tlo[3 * i + k]) return;
    const int fi = order[i], fj = order[j];
    if (cut[fi] && cut[fj]) return;
    int shared = 0, corner_i = -1, corner_j = -1;   // edge neighbours always touch
    for (int x = 0; x < 3; ++x)
      for (int y = 0; y < 3; ++y)
        if (F(fi, x) == F(fj, y)) {
          ++shared;
          corner_i = x;
          corner_j = y;
        }
    if (shared < 2 &&
        triangles_intersect(&corners[9 * size_t(i)], &corners[9 * size_t(j)], corner_i, corner_j))
      cut[fi] = cut[fj] = 1;
  };
  bvh_.visit_overlapping_leaves(nullptr, test_pair);

  // Regions: faces joined across edges, never through a cut face. Depth = steps from a cut.
  std::vector<int> region(nf, -1), depth(nf, -1), queue;
  queue.reserve(nf);
  for (int f = 0; f < nf; ++f)
    if (cut[f]) {
      depth[f] = 0;
      queue.push_back(f);
    }
  for (size_t q = 0; q < queue.size(); ++q)
    for (int k = 0; k < 3; ++k) {
      const int g = neighbour[3 * size_t(queue[q]) + k];
      if (g >= 0 && depth[g] < 0) {
        depth[g] = depth[queue[q]] + 1;
        queue.push_back(g);
      }
    }
  int regions = 0;
  std::vector<int> members;
  buried_count_ = 0;
  for (int seed = 0; seed < nf; ++seed) {
    if (cut[seed] || region[seed] >= 0) continue;
    members.assign(1, seed);
    region[seed] = regions;
    int deepest = seed;
    for (size_t q = 0; q < members.size(); ++q) {
      const int f = members[q];
      if (depth[f] > depth[deepest] ||
          (depth[f] == depth[deepest] && face_normal_.row(deepest).squaredNorm() == 0))
        deepest = f;
      for (int k = 0; k < 3; ++k) {
        const int g = neighbour[3 * size_t(f) + k];
        if (g >= 0 && !cut[g] && region[g] < 0) {
          region[g] = regions;
          members.push_back(g);
        }
      }
    }
    ++regions;
    const Vec3 c = (Vec3(bvh_.V_.row(F(deepest, 0))) + Vec3(bvh_.V_.row(F(deepest, 1))) +
                    Vec3(bvh_.V_.row(F(deepest, 2)))) / 3.0;
    const Vec3 probe = c + 1e-5 * bvh_.scale_ * Vec3(face_normal_.row(deepest).transpose());
    if (winding_number(probe) > 0.5)
      for (int f : members) buried_[f] = 1;
  }
  for (int f = 0; f < nf; ++f) {
    buried_[f] |= cut[f];
    buried_count_ += buried_[f];
  }
}

double InsideTest::winding_number_exact(const Vec3& p) const {
  const auto& corners = bvh_.corners_;
  double sum = 0;
  for (size_t t = 0; t < corners.size() / 9; ++t) sum += solid_angle(p, &corners[9 * t]);
  return sum / (4 * kPi);
}

double InsideTest::winding_number(const Vec3& p) const {
  const auto& nodes = bvh_.nodes_;
  const auto& corners = bvh_.corners_;
  if (nodes.empty() || !p.allFinite()) return 0;
  // Nodes farther than beta radii are expanded to second order about their centre (Barill et
  // al. 2018, §3.3); with beta = 2 the error is below about 0.05, under 0.01 on average near a
  // body's surface, ample for the 0.5 threshold.
  constexpr double beta = 2.0;
  double sum = 0;   // times 4 pi
  int stack[kStackSize];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const int i = stack[--sp];
    const WindingNode& w = winding_nodes_[i];
    const Vec3 r = w.centre - p;
    const double d2 = r.squaredNorm();
    if (d2 > beta * beta * w.radius * w.radius) {
      // Gradient and Hessian of the Green's function 1/|x - p| at the centre, applied to the
      // area-weighted normal and to the first moment of the normals.
      const double d = std::sqrt(d2), inv3 = 1.0 / (d2 * d), inv5 = inv3 / d2;
      sum += w.normal.dot(r) * inv3 + w.moment.trace() * inv3 - 3 * r.dot(w.moment * r) * inv5;
      continue;
    }
    const auto& node = nodes[i];
    if (node.leaf()) {
      for (int t = node.index; t < node.index + node.count; ++t)
        sum += solid_angle(p, &corners[9 * size_t(t)]);
      continue;
    }
    stack[sp++] = node.index + 1;
    stack[sp++] = node.index;
  }
  return sum / (4 * kPi);
}

double InsideTest::signed_distance(const Vec3& p, ClosestPoint* closest,
                                   double max_distance) const {
  const ClosestPoint c = bvh_.closest(p, max_distance);
  if (closest) *closest = c;
  if (c.triangle < 0) {
    if (bvh_.empty() || !p.allFinite()) return std::numeric_limits<double>::infinity();
    return winding_number(p) > 0.5 ? -max_distance : max_distance;
  }
  if (c.distance == 0) return 0;
  bool is_inside;
  if (!watertight_) {
    is_inside = winding_number(p) > 0.5;
  } else {
    // Pseudo-normal of the closest feature: barycentrics are exactly 0 off a feature.
    const int f = c.triangle;
    const int zeros = (c.bary[0] == 0) + (c.bary[1] == 0) + (c.bary[2] == 0);
    Vec3 n;
    if (zeros >= 2) {
      const int k = c.bary[0] != 0 ? 0 : (c.bary[1] != 0 ? 1 : 2);
      n = vertex_pseudo_normal_.row(bvh_.F_(f, k));
    } else if (zeros == 1) {
      const int k = c.bary[0] == 0 ? 0 : (c.bary[1] == 0 ? 1 : 2);
      n = edge_pseudo_normal_.row(3 * f + (k + 1) % 3);   // the edge opposite corner k
    } else {
      n = face_normal_.row(f);
    }
    const double s = (p - c.point).dot(n);
    if (std::abs(s) > 1e-12 * c.distance * n.norm())
      is_inside = s < 0;
    else
      is_inside = winding_number(p) > 0.5;   // zero-area feature: no usable normal
    // Outside a buried sheet may still be inside the part that buries it. (Inside any sheet is
    // inside the body: a closer exposed surface would lie between.)
    if (!is_inside && buried_[f]) is_inside = winding_number(p) > 0.5;
  }
  return is_inside ? -c.distance : c.distance;
}

}  // namespace gf
