#include "girth.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <limits>
#include <unordered_map>

#include <Eigen/Dense>

namespace gf {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kSamePoint_m = 1e-10;   // section points closer than this are one point

// An orthonormal frame of the plane: e1 points to the front (+Z projected into the plane, or
// +X for a plane facing front), e2 = n x e1, so e1 x e2 = n.
struct PlaneFrame {
  Vec3 origin, n, e1, e2;
  Eigen::Vector2d to2d(const Vec3& p) const {
    const Vec3 d = p - origin;
    return {d.dot(e1), d.dot(e2)};
  }
};

PlaneFrame make_frame(const Plane& plane) {
  const double len = plane.normal.norm();
  if (!(len > 0) || !std::isfinite(len) || !plane.point.allFinite())
    throw Error(Status::invalid_argument,
                "girth plane needs a finite point and a non-zero finite normal");
  PlaneFrame f;
  f.origin = plane.point;
  f.n = plane.normal / len;
  Vec3 front = Vec3::UnitZ() - f.n * f.n.z();
  if (front.norm() < 1e-3) front = Vec3::UnitX() - f.n * f.n.x();
  f.e1 = front.normalized();
  f.e2 = f.n.cross(f.e1);
  return f;
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

double point_segment_distance(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                              const Eigen::Vector2d& b) {
  const Eigen::Vector2d ab = b - a;
  const double l2 = ab.squaredNorm();
  const double t = l2 > 0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).norm();
}

// Cleans a walked chain: drops repeated points, orients it counter-clockwise about n, starts
// a closed loop at its front-most point. Returns false for a chain that degenerates to a point.
bool finish_loop(SectionLoop& loop, const PlaneFrame& frame) {
  std::vector<SectionPoint>& pts = loop.points;
  std::vector<SectionPoint> kept;
  kept.reserve(pts.size());
  for (const SectionPoint& q : pts)
    if (kept.empty() || (q.p - kept.back().p).norm() > kSamePoint_m) kept.push_back(q);
  if (loop.closed && kept.size() > 1 && (kept.front().p - kept.back().p).norm() <= kSamePoint_m)
    kept.pop_back();
  pts.swap(kept);
  if (pts.size() < 2 || (loop.closed && pts.size() < 3)) return false;

  double area2 = 0;   // twice the signed area of the (closed-up) polygon in the plane
  std::vector<Eigen::Vector2d> q(pts.size());
  for (size_t i = 0; i < pts.size(); ++i) q[i] = frame.to2d(pts[i].p);
  for (size_t i = 0; i < q.size(); ++i) area2 += cross2(q[i], q[(i + 1) % q.size()]);
  if (area2 < 0) {
    std::reverse(pts.begin(), pts.end());
    std::reverse(q.begin(), q.end());
  }
  if (loop.closed) {
    size_t front = 0;
    for (size_t i = 1; i < q.size(); ++i)
      if (q[i].x() > q[front].x()) front = i;
    std::rotate(pts.begin(), pts.begin() + front, pts.end());
  }
  return true;
}

// Uniform cubic B-spline basis and its derivative at local parameter f in [0, 1].
void bspline_basis(double f, double b[4]) {
  const double g = 1 - f, f2 = f * f, f3 = f2 * f;
  b[0] = g * g * g / 6;
  b[1] = (3 * f3 - 6 * f2 + 4) / 6;
  b[2] = (-3 * f3 + 3 * f2 + 3 * f + 1) / 6;
  b[3] = f3 / 6;
}
void bspline_basis_derivative(double f, double b[4]) {
  const double g = 1 - f;
  b[0] = -0.5 * g * g;
  b[1] = 1.5 * f * f - 2 * f;
  b[2] = -1.5 * f * f + f + 0.5;
  b[3] = 0.5 * f * f;
}

// Segment k and local parameter f of the periodic parameter u for n control points.
void locate(double u, int n, int* k, double* f) {
  double x = u * n;
  x -= std::floor(x / n) * n;
  int i = int(std::floor(x));
  if (i >= n) i = n - 1;
  if (i < 0) i = 0;
  *k = i;
  *f = std::min(1.0, std::max(0.0, x - i));
}

int wrap(int i, int n) { return ((i % n) + n) % n; }

Vec3 length_weighted_centroid(const MatX3& polygon) {
  Vec3 c = Vec3::Zero();
  double total = 0;
  for (int i = 0; i < polygon.rows(); ++i) {
    const Vec3 a = polygon.row(i), b = polygon.row((i + 1) % polygon.rows());
    const double l = (b - a).norm();
    c += 0.5 * l * (a + b);
    total += l;
  }
  return total > 0 ? Vec3(c / total) : Vec3(polygon.colwise().mean().transpose());
}

// Crossing-number test of q against the closed polygon poly.
bool inside_polygon(const Eigen::Vector2d& q, const std::vector<Eigen::Vector2d>& poly) {
  bool inside = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Eigen::Vector2d &a = poly[i], &b = poly[j];
    if ((a.y() > q.y()) != (b.y() > q.y()) &&
        q.x() < a.x() + (q.y() - a.y()) * (b.x() - a.x()) / (b.y() - a.y()))
      inside = !inside;
  }
  return inside;
}

std::string plane_text(const Plane& plane) {
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", plane.point.x(), plane.point.y(),
                plane.point.z());
  return buf;
}

}  // namespace

std::vector<SectionLoop> plane_sections(const TriMesh& mesh, const Plane& plane) {
  const PlaneFrame frame = make_frame(plane);
  const MatX3& V = mesh.V;
  const MatX3i& F = mesh.F;
  const int nv = int(V.rows());
  if (!V.allFinite())
    throw Error(Status::invalid_argument, "mesh has non-finite vertex positions");
  if (F.size() > 0 && (F.minCoeff() < 0 || F.maxCoeff() >= nv))
    throw Error(Status::invalid_argument, "mesh has face indices out of range");

  // Signed distances; a vertex exactly on the plane is taken as above it (simulation of
  // simplicity), so a crossed triangle always has exactly two crossed edges.
  VecX d(nv);
  std::vector<char> above(nv);
  for (int i = 0; i < nv; ++i) {
    d[i] = frame.n.dot(V.row(i).transpose() - frame.origin);
    above[i] = d[i] >= 0;
  }

  struct Node {
    SectionPoint sp;
    int adj[2] = {-1, -1};
  };
  std::vector<Node> nodes;
  std::unordered_map<std::uint64_t, int> node_of_edge;
  auto node = [&](int a, int b) {
    if (a > b) std::swap(a, b);
    const std::uint64_t key = (std::uint64_t(a) << 32) | std::uint32_t(b);
    auto it = node_of_edge.find(key);
    if (it != node_of_edge.end()) return it->second;
    Node nd;
    const double s = d[a] / (d[a] - d[b]);   // sides differ, so d[a] - d[b] != 0
    nd.sp = {a, b, s, (1 - s) * V.row(a).transpose() + s * V.row(b).transpose()};
    nodes.push_back(nd);
    node_of_edge.emplace(key, int(nodes.size()) - 1);
    return int(nodes.size()) - 1;
  };
  auto free_slot = [&](int i) { return nodes[i].adj[0] < 0 ? 0 : nodes[i].adj[1] < 0 ? 1 : -1; };

  for (int f = 0; f < F.rows(); ++f) {
    int crossed[2], c = 0;
    for (int k = 0; k < 3; ++k) {
      const int i = F(f, k), j = F(f, (k + 1) % 3);
      if (above[i] != above[j]) crossed[c++] = k;
    }
    if (c != 2) continue;
    const int u = node(F(f, crossed[0]), F(f, (crossed[0] + 1) % 3));
    const int w = node(F(f, crossed[1]), F(f, (crossed[1] + 1) % 3));
    const int su = free_slot(u), sw = free_slot(w);
    if (su < 0 || sw < 0) continue;   // a non-manifold edge: keep the first two triangles
    nodes[u].adj[su] = w;
    nodes[w].adj[sw] = u;
  }

  std::vector<SectionLoop> loops;
  std::vector<char> used(nodes.size(), 0);
  auto degree = [&](int i) { return int(nodes[i].adj[0] >= 0) + int(nodes[i].adj[1] >= 0); };
  auto walk = [&](int start) {
    SectionLoop loop;
    int cur = start;
    for (size_t guard = 0; guard <= nodes.size(); ++guard) {
      used[cur] = 1;
      loop.points.push_back(nodes[cur].sp);
      int next = -1;
      for (int c : nodes[cur].adj)
        if (c >= 0 && !used[c]) {
          next = c;
          break;
        }
      if (next < 0) break;
      cur = next;
    }
    loop.closed = loop.points.size() >= 3 && degree(start) == 2 &&
                  (nodes[cur].adj[0] == start || nodes[cur].adj[1] == start);
    if (finish_loop(loop, frame)) loops.push_back(std::move(loop));
  };
  // Open chains first (from their ends), then what is left is closed loops.
  for (size_t i = 0; i < nodes.size(); ++i)
    if (!used[i] && degree(int(i)) <= 1) walk(int(i));
  for (size_t i = 0; i < nodes.size(); ++i)
    if (!used[i]) walk(int(i));
  return loops;
}

std::vector<SectionPoint> garment_section(const TriMesh& garment, const Plane& plane) {
  std::vector<SectionLoop> loops = plane_sections(garment, plane);
  if (loops.empty()) return {};
  const PlaneFrame frame = make_frame(plane);
  const Eigen::Vector2d o(0, 0);   // plane.point in the frame
  int best = -1;
  bool best_encloses = false;
  double best_distance = std::numeric_limits<double>::infinity();
  for (size_t l = 0; l < loops.size(); ++l) {
    const auto& pts = loops[l].points;
    const size_t m = pts.size();
    std::vector<Eigen::Vector2d> q(m);
    for (size_t i = 0; i < m; ++i) q[i] = frame.to2d(pts[i].p);
    double winding = 0, distance = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < m; ++i) {
      const Eigen::Vector2d& a = q[i];
      const Eigen::Vector2d& b = q[(i + 1) % m];
      winding += std::atan2(cross2(a - o, b - o), (a - o).dot(b - o));
      if (loops[l].closed || i + 1 < m)
        distance = std::min(distance, point_segment_distance(o, a, b));
    }
    const bool encloses = std::abs(winding) > kPi;   // |winding number| > 1/2
    if ((encloses && !best_encloses) ||
        (encloses == best_encloses && distance < best_distance)) {
      best = int(l);
      best_encloses = encloses;
      best_distance = distance;
    }
  }
  return loops[best].points;
}

double section_length_m(const std::vector<SectionPoint>& section, bool closed) {
  double len = 0;
  const size_t m = section.size();
  for (size_t i = 0; i + 1 < m; ++i) len += (section[i + 1].p - section[i].p).norm();
  if (closed && m > 2) len += (section.front().p - section.back().p).norm();
  return len;
}

double convex_hull_length_m(const std::vector<SectionPoint>& section, const Plane& plane) {
  if (section.size() < 2) return 0;
  const PlaneFrame frame = make_frame(plane);
  std::vector<Eigen::Vector2d> q(section.size());
  for (size_t i = 0; i < q.size(); ++i) q[i] = frame.to2d(section[i].p);
  std::sort(q.begin(), q.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() != b.x() ? a.x() < b.x() : a.y() < b.y();
  });
  // Andrew's monotone chain: lower hull then upper hull.
  std::vector<Eigen::Vector2d> hull(2 * q.size());
  size_t k = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    while (k >= 2 && cross2(hull[k - 1] - hull[k - 2], q[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = q[i];
  }
  for (size_t i = q.size() - 1, lower = k + 1; i-- > 0;) {
    while (k >= lower && cross2(hull[k - 1] - hull[k - 2], q[i] - hull[k - 2]) <= 0) --k;
    hull[k++] = q[i];
  }
  double len = 0;
  for (size_t i = 0; i + 1 < k; ++i) len += (hull[i + 1] - hull[i]).norm();
  return len;   // hull[k-1] == hull[0]: the loop is already closed
}

double body_girth_m(const TriMesh& body, const Plane& plane) {
  const std::vector<SectionPoint> loop = garment_section(body, plane);
  return loop.empty() ? 0.0 : convex_hull_length_m(loop, plane);
}

double body_girth_inside_m(const TriMesh& body, const Plane& plane,
                           const std::vector<SectionPoint>& garment_loop) {
  if (garment_loop.size() < 3) return body_girth_m(body, plane);
  const PlaneFrame frame = make_frame(plane);
  std::vector<Eigen::Vector2d> poly(garment_loop.size());
  for (size_t i = 0; i < poly.size(); ++i) poly[i] = frame.to2d(garment_loop[i].p);
  std::vector<SectionPoint> wrapped;
  for (const SectionLoop& loop : plane_sections(body, plane)) {
    size_t inside = 0;
    for (const SectionPoint& sp : loop.points) inside += inside_polygon(frame.to2d(sp.p), poly);
    if (2 * inside >= loop.points.size())
      wrapped.insert(wrapped.end(), loop.points.begin(), loop.points.end());
  }
  return wrapped.size() >= 3 ? convex_hull_length_m(wrapped, plane) : body_girth_m(body, plane);
}

Vec3 GirthCurve::point_at(double u) const {
  const int n = int(control.rows());
  if (n == 0) return Vec3::Zero();
  int k;
  double f, b[4];
  locate(u, n, &k, &f);
  bspline_basis(f, b);
  Vec3 p = Vec3::Zero();
  for (int i = 0; i < 4; ++i) p += b[i] * control.row(wrap(k - 1 + i, n)).transpose();
  return p;
}

MatX3 GirthCurve::sample(int n) const {
  MatX3 out(std::max(n, 0), 3);
  for (int j = 0; j < out.rows(); ++j) out.row(j) = point_at(double(j) / n).transpose();
  return out;
}

double girth_curve_length_m(const MatX3& control) {
  const int n = int(control.rows());
  if (n < 2) return 0;
  // 5-point Gauss-Legendre on each half of every segment: the speed is smooth there.
  static const double x[5] = {-0.9061798459386640, -0.5384693101056831, 0.0,
                              0.5384693101056831, 0.9061798459386640};
  static const double w[5] = {0.2369268850561891, 0.4786286704993665, 0.5688888888888889,
                              0.4786286704993665, 0.2369268850561891};
  double len = 0, b[4];
  for (int k = 0; k < n; ++k)
    for (int half = 0; half < 2; ++half)
      for (int g = 0; g < 5; ++g) {
        const double f = 0.25 * (x[g] + 1) + 0.5 * half;
        bspline_basis_derivative(f, b);
        Vec3 dc = Vec3::Zero();
        for (int i = 0; i < 4; ++i) dc += b[i] * control.row(wrap(k - 1 + i, n)).transpose();
        len += 0.25 * w[g] * dc.norm();
      }
  return len;
}

GirthCurve fit_girth_curve(const std::vector<SectionPoint>& section, int control_points) {
  const int n = control_points;
  if (n < 4)
    throw Error(Status::invalid_argument, "a girth curve needs at least 4 control points");
  const int m = int(section.size());
  if (m < 3)
    throw Error(Status::degenerate_input, "a girth curve needs a section of at least 3 points");

  GirthCurve curve;
  curve.parameter.resize(m);
  double total = 0;
  for (int j = 0; j < m; ++j) {
    curve.parameter[j] = total;
    total += (section[(j + 1) % m].p - section[j].p).norm();
  }
  if (!(total > 0) || !std::isfinite(total))
    throw Error(Status::degenerate_input, "the girth section has zero length");
  curve.parameter /= total;

  // Normal equations of the least-squares fit (n is small: dense is cheapest).
  Eigen::MatrixXd AtA = Eigen::MatrixXd::Zero(n, n);
  Eigen::MatrixXd AtB = Eigen::MatrixXd::Zero(n, 3);
  for (int j = 0; j < m; ++j) {
    int k;
    double f, b[4];
    locate(curve.parameter[j], n, &k, &f);
    bspline_basis(f, b);
    int idx[4];
    for (int i = 0; i < 4; ++i) idx[i] = wrap(k - 1 + i, n);
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) AtA(idx[r], idx[c]) += b[r] * b[c];
      AtB.row(idx[r]) += b[r] * section[j].p.transpose();
    }
  }
  // A tiny periodic bending term (second differences of the control polygon): keeps the
  // system definite when the section has fewer points than the curve has spans.
  const double bend = 1e-6 * double(m) / n;
  static const double stencil[3] = {1, -2, 1};
  for (int i = 0; i < n; ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c)
        AtA(wrap(i - 1 + r, n), wrap(i - 1 + c, n)) += bend * stencil[r] * stencil[c];

  Eigen::LDLT<Eigen::MatrixXd> ldlt(AtA);
  if (ldlt.info() != Eigen::Success)
    throw Error(Status::solver_failed, "the girth curve fit could not be solved");
  const Eigen::MatrixXd P = ldlt.solve(AtB);
  curve.control = P;
  curve.length_m = girth_curve_length_m(curve.control);
  return curve;
}

namespace {

std::vector<SectionPoint> section_or_throw(const TriMesh& garment, const Plane& plane) {
  std::vector<SectionPoint> section = garment_section(garment, plane);
  if (section.empty())
    throw Error(Status::no_overlap, "girth plane at " + plane_text(plane) + " misses the garment");
  return section;
}

// Target length for `length` and `ease` (§5.4: ease over the body's girth in the same plane).
double scaled_target_length(const std::vector<SectionPoint>& section, const TriMesh& body,
                            const GirthTarget& target) {
  double length = target.value_m;
  if (target.kind == GirthTarget::ease) {
    const double body_girth = body_girth_inside_m(body, target.plane, section);
    if (!(body_girth > 0))
      throw Error(Status::no_overlap,
                  "girth plane at " + plane_text(target.plane) + " misses the body");
    length = body_girth + target.value_m;
  }
  if (!(length > 0) || !std::isfinite(length))
    throw Error(Status::invalid_argument, "the target girth length must be positive");
  return length;
}

void check_edited_control(const GirthTarget& target) {
  if (target.control.rows() < 4 || !target.control.allFinite())
    throw Error(Status::invalid_argument,
                "an edited girth curve needs at least 4 finite control points");
}

}  // namespace

double girth_target_length_m(const TriMesh& garment, const TriMesh& body,
                             const GirthTarget& target) {
  const std::vector<SectionPoint> section = section_or_throw(garment, target.plane);
  switch (target.kind) {
    case GirthTarget::none: return 0;
    case GirthTarget::control_points:
      check_edited_control(target);
      return girth_curve_length_m(target.control);
    default: return scaled_target_length(section, body, target);
  }
}

std::vector<SurfaceConstraint> girth_constraints(const TriMesh& garment, const TriMesh& body,
                                                 const GirthTarget& target, double lambda) {
  const std::vector<SectionPoint> section = section_or_throw(garment, target.plane);
  if (target.kind == GirthTarget::none) return {};
  if (!(lambda > 0) || !std::isfinite(lambda))
    throw Error(Status::invalid_argument, "girth constraint weight lambda must be positive");

  GirthCurve fitted, goal;
  if (target.kind == GirthTarget::control_points) {
    check_edited_control(target);
    // Fit with as many control points as were edited, so that parameters correspond.
    fitted = fit_girth_curve(section, int(target.control.rows()));
    goal.control = target.control;
  } else {
    fitted = fit_girth_curve(section);
    const double length = scaled_target_length(section, body, target);
    if (!(fitted.length_m > 0))
      throw Error(Status::degenerate_input, "the garment's girth curve has zero length");
    // Uniform scaling about a point of the plane keeps the curve in the plane and scales its
    // length linearly: one step is exact; a second only mops up rounding.
    const Vec3 c = length_weighted_centroid(fitted.sample(8 * int(fitted.control.rows())));
    goal.control = fitted.control;
    for (int it = 0; it < 3; ++it) {
      const double l = girth_curve_length_m(goal.control);
      if (std::abs(l - length) <= 1e-12 * length) break;
      const double scale = length / l;
      for (int i = 0; i < goal.control.rows(); ++i)
        goal.control.row(i) = (c + scale * (goal.control.row(i).transpose() - c)).transpose();
    }
  }
  goal.length_m = girth_curve_length_m(goal.control);

  std::vector<SurfaceConstraint> out;
  out.reserve(section.size());
  for (size_t j = 0; j < section.size(); ++j) {
    const SectionPoint& sp = section[j];
    SurfaceConstraint sc;
    if (sp.s <= 0 || sp.s >= 1) {   // the plane passes through a vertex of the edge
      sc.vertex = Eigen::Vector3i(sp.s <= 0 ? sp.a : sp.b, -1, -1);
      sc.weight = Vec3(1, 0, 0);
    } else {
      sc.vertex = Eigen::Vector3i(sp.a, sp.b, -1);
      sc.weight = Vec3(1 - sp.s, sp.s, 0);
    }
    sc.target = goal.point_at(fitted.parameter[Eigen::Index(j)]);
    sc.lambda = lambda;
    out.push_back(sc);
  }
  return out;
}

}  // namespace gf
