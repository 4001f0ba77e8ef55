// Exact tests of one triangle against a line, a point and another triangle: what the BVH's
// leaves and the inside test run per triangle. Header-only so that both inline them. A triangle
// is given as its 9 corner coordinates (x0 y0 z0 x1 ... z2), as the BVH stores its leaves.
#pragma once
#include <cmath>

#include "types.h"

namespace gf {

using Map3 = Eigen::Map<const Vec3>;

// Möller–Trumbore with a small tolerance on the barycentrics, so that a line through a shared
// edge cannot slip between its two triangles (duplicates are merged by the caller).
inline bool intersect_triangle(const Vec3& o, const Vec3& d, const double* c, double& t, Vec3& bary) {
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

// Signed solid angle of triangle (a, b, c) seen from q, positive from behind (Van Oosterom &
// Strackee 1983); the winding number is the sum over triangles divided by 4 pi.
inline double solid_angle(const Vec3& q, const double* c) {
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
inline bool triangles_intersect(const double* t, const double* u, int corner_t, int corner_u) {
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

}  // namespace gf
