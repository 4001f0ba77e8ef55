#include "edge_contact.h"

#include <algorithm>
#include <unordered_map>

#include "adjust_state.h"
#include "mesh_geometry.h"

namespace gf {

namespace {

// A point inside the body leaves along G's outward normal (the cloth goes out over the
// feature, as aim_along_garment sends vertices) when the body ends within twice its closest
// depth plus this along it; else by the closest way out.
constexpr double kNormalExitReach = 0.02;
// A body edge whose outer end lies farther than this beyond a triangle of G is not a feature
// poking through it (a hand beyond a cuff): left to the cover test.
constexpr double kMaxPoke = 0.03;
// The final step moves what still crosses, up to this many rounds (each tests only what moved).
constexpr int kSettleRounds = 8;
// ... and moves a point of G at most this far in one round.
constexpr double kMaxSettleStep = 0.01;
// A contact that persists after a solve is pulled this much harder on the next, up to the most.
constexpr double kEdgeGrowth = 4.0;
constexpr double kMaxEdgeWeight = 1e5;

struct Crossing {
  double t;
  int triangle;
};

// Keeps, per key, the contact with the largest move.
class ContactSet {
 public:
  explicit ContactSet(std::vector<EdgeContact>& out) : out_(out) {
    for (size_t i = 0; i < out.size(); ++i) at_[out[i].key] = i;
  }
  void add(const EdgeContact& c) {
    const auto [it, fresh] = at_.try_emplace(c.key, out_.size());
    if (fresh) out_.push_back(c);
    else if (c.move > out_[it->second].move) out_[it->second] = c;
  }

 private:
  std::vector<EdgeContact>& out_;
  std::unordered_map<long long, size_t> at_;
};

// Where m, a point of G between two crossings of the body, goes: out along G's normal ng
// through the first exit there when that is near, else by the closest way out.
bool exit_point(const Vec3& m, const Vec3& ng, const EdgeContactBody& body, Vec3& goal) {
  ClosestPoint cp;
  const double sd = body.inside.signed_distance(m, &cp);
  if (cp.triangle < 0) return false;
  const ClosestPoint out = sd < 0 ? body.inside.way_out(m, cp) : cp;
  const double depth = sd < 0 ? out.distance : 0.0;
  const MatX3i& BF = body.inside.bvh().triangles();
  if (ng.squaredNorm() > 0.25) {
    const RayHit h = body.inside.bvh().raycast(m, ng, 2 * depth + kNormalExitReach);
    if (h.triangle >= 0) {
      const Vec3 beyond = m + (h.t + body.offset) * ng;
      if (body.inside.signed_distance(beyond) > 0) {
        goal = beyond;
        return true;
      }
    }
  }
  if (!(sd < 0)) {   // between two sheets of an open layer: a small push out
    goal = m + body.offset * (ng.squaredNorm() > 0.25 ? ng : Vec3(interpolated_normal(BF, body.normals, cp.triangle, cp.bary)));
    return true;
  }
  Vec3 nh = interpolated_normal(BF, body.normals, out.triangle, out.bary);
  const Vec3 way = out.point - m;
  if (way.norm() > 1e-6 && way.dot(nh) > 0) nh = way.normalized();
  goal = out.point + body.offset * nh;
  return true;
}

}  // namespace

std::vector<int> side_edge_ids(const MatX3i& F) {
  std::vector<std::pair<std::pair<int, int>, int>> sides;   // (edge a < b, side 3 t + k)
  sides.reserve(3 * size_t(F.rows()));
  for (int t = 0; t < F.rows(); ++t)
    for (int k = 0; k < 3; ++k) {
      const int a = F(t, k), b = F(t, (k + 1) % 3);
      sides.push_back({{std::min(a, b), std::max(a, b)}, 3 * t + k});
    }
  std::sort(sides.begin(), sides.end());
  std::vector<int> id(sides.size());
  int edges = -1;
  for (size_t i = 0; i < sides.size(); ++i) {
    if (i == 0 || sides[i].first != sides[i - 1].first) ++edges;
    id[size_t(sides[i].second)] = edges;
  }
  return id;
}

namespace {

// Distance between the segments p0 - p1 and q0 - q1: the closest pair of their parameters,
// each clamped to [0, 1] in turn.
double segment_distance(const Vec3& p0, const Vec3& p1, const Vec3& q0, const Vec3& q1) {
  const Vec3 d1 = p1 - p0, d2 = q1 - q0, r = p0 - q0;
  const double a = d1.squaredNorm(), e = d2.squaredNorm(), f = d2.dot(r);
  constexpr double kTiny = 1e-30;
  double s = 0, t = 0;
  if (a <= kTiny) {
    t = e <= kTiny ? 0.0 : std::clamp(f / e, 0.0, 1.0);
  } else {
    const double c = d1.dot(r);
    if (e <= kTiny) {
      s = std::clamp(-c / a, 0.0, 1.0);
    } else {
      const double b = d1.dot(d2), denom = a * e - b * b;
      s = denom > 0 ? std::clamp((b * f - c * e) / denom, 0.0, 1.0) : 0.0;
      t = (b * s + f) / e;
      if (t < 0) t = 0, s = std::clamp(-c / a, 0.0, 1.0);
      else if (t > 1) t = 1, s = std::clamp((b - c) / a, 0.0, 1.0);
    }
  }
  return (p0 + s * d1 - q0 - t * d2).norm();
}

}  // namespace

// Without a crossing, the closest pair of a segment and a triangle has an end of the segment
// or a side of the triangle in it; a segment through the plane inside the triangle touches it.
double segment_triangle_clearance(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b,
                                  const Vec3& c, double cap) {
  const Vec3 n = (b - a).cross(c - a);
  const double len = n.norm();
  Vec3 point, bary;
  if (len > 0) {
    const double dp = (p - a).dot(n) / len, dq = (q - a).dot(n) / len;
    if (dp * dq > 0 && std::min(std::abs(dp), std::abs(dq)) >= cap) return cap;
    if (!(dp * dq > 0)) {
      if (dp == dq) return 0.0;   // in the plane: may lie on the triangle
      const Vec3 x = p + dp / (dp - dq) * (q - p);
      if (closest_point_on_triangle(x, a, b, c, point, bary) <= 1e-18) return 0.0;
    }
  }
  double d2 = std::min(closest_point_on_triangle(p, a, b, c, point, bary),
                       closest_point_on_triangle(q, a, b, c, point, bary));
  double d = std::sqrt(d2);
  d = std::min({d, segment_distance(p, q, a, b), segment_distance(p, q, b, c), segment_distance(p, q, c, a)});
  // Rounding must not make an edge look farther than it is.
  return std::clamp(d * (1 - 1e-9) - 1e-12, 0.0, cap);
}

namespace {

// Ends this far on one side of a triangle's plane are taken as not crossing it without the
// exact test (which would say the same: its t lies outside the segment by far more than it
// rounds).
constexpr double kOneSide_m = 1e-9;

// Whether p - q crosses triangle (a, b, c) (segment_crosses_triangle, t along p -> q); where not
// and with `clear`, lowers *clear to their distance.
bool crossing_or_clearance(const Vec3& p, const Vec3& q, const Vec3& a, const Vec3& b, const Vec3& c,
                           double& t, double* clear) {
  const Vec3 n = (b - a).cross(c - a);
  const double len = n.norm();
  if (len > 0) {
    const double dp = (p - a).dot(n) / len, dq = (q - a).dot(n) / len;
    const double nearer = std::min(std::abs(dp), std::abs(dq));
    if (dp * dq > 0 && nearer > kOneSide_m) {
      if (clear && nearer < *clear) *clear = segment_triangle_clearance(p, q, a, b, c, *clear);
      return false;
    }
  }
  if (segment_crosses_triangle(p, q, a, b, c, t)) return true;
  if (clear && *clear > 0) *clear = segment_triangle_clearance(p, q, a, b, c, *clear);
  return false;
}

}  // namespace

void outward_normals(const MatX3& X, const MatX3i& F, const std::vector<double>& side, MatX3& face_out,
                     MatX3& vertex_out) {
  face_out.setZero(F.rows(), 3);
  vertex_out.setZero(X.rows(), 3);
  for (int f = 0; f < F.rows(); ++f) {
    const Vec3 a = X.row(F(f, 0)), b = X.row(F(f, 1)), c = X.row(F(f, 2));
    const Vec3 n2 = side[size_t(f)] * (b - a).cross(c - a);
    const double len = n2.norm();
    if (len > 0) face_out.row(f) = (n2 / len).transpose();
    for (int k = 0; k < 3; ++k) vertex_out.row(F(f, k)) += n2.transpose();
  }
  for (int i = 0; i < X.rows(); ++i) {
    const double len = vertex_out.row(i).norm();
    if (len > 0) vertex_out.row(i) /= len;
  }
}

int garment_edges_through_body(const MatX3& X, const std::vector<Eigen::Vector2i>& edges,
                               const std::vector<char>* test, const MatX3& vertex_out,
                               const EdgeContactBody& body, std::vector<EdgeContact>& out,
                               std::vector<double>* clearance) {
  const TriangleBvh& bvh = body.inside.bvh();
  const MatX3& W = bvh.positions();
  const MatX3i& G = bvh.triangles();
  const long long nv = X.rows();
  ContactSet contacts(out);
  std::vector<int> near;
  std::vector<Crossing> cross;
  int count = 0;
  for (size_t e = 0; e < edges.size(); ++e) {
    if (test && !(*test)[e]) continue;
    const int a = edges[e][0], b = edges[e][1];
    const Vec3 pa = X.row(a), pb = X.row(b);
    // A triangle beyond the reach around the edge's ball is farther from the edge than that.
    const double reach = clearance ? kClearanceReach : 0.0;
    bvh.triangles_near(0.5 * (pa + pb), 0.5 * (pb - pa).norm() + reach, near);
    cross.clear();
    double clear = reach;
    for (int t : near) {
      const Vec3 w0 = W.row(G(t, 0)), w1 = W.row(G(t, 1)), w2 = W.row(G(t, 2));
      double s;
      if (body.tested(t) && crossing_or_clearance(pa, pb, w0, w1, w2, s, clearance && cross.empty() ? &clear : nullptr))
        cross.push_back({s, t});
    }
    if (clearance) (*clearance)[e] = cross.empty() ? clear : 0.0;
    if (cross.empty()) continue;
    ++count;
    std::sort(cross.begin(), cross.end(), [](const Crossing& x, const Crossing& y) { return x.t < y.t; });
    const double sa = body.inside.signed_distance(pa), sb = body.inside.signed_distance(pb);
    const Vec3 ng = vertex_out.row(a) + vertex_out.row(b);
    const Vec3 ngu = ng.norm() > 1e-9 ? Vec3(ng.normalized()) : Vec3::Zero();
    // Inside stretches strictly between two crossings; the stretch at an end inside the body
    // is that vertex's own test's (detect_inside).
    for (size_t k = sa >= 0 ? 0 : 1; k + 1 < cross.size(); k += 2) {
      const double tm = 0.5 * (cross[k].t + cross[k + 1].t);
      const Vec3 m = (1 - tm) * pa + tm * pb;
      Vec3 goal;
      if (!exit_point(m, ngu, body, goal)) continue;
      contacts.add({a * nv + b, Eigen::Vector3i(a, b, -1), Vec3(1 - tm, tm, 0), goal, (goal - m).norm()});
    }
    // One crossing with both ends outside by the signed distance (an open under layer): the
    // end behind the crossed triangle comes out in front of it.
    if (cross.size() % 2 == 1 && sa >= 0 && sb >= 0) {
      for (const auto& [end, c] : {std::pair<int, Crossing>(b, cross.back()), {a, cross.front()}}) {
        const Vec3 w0 = W.row(G(c.triangle, 0)), w1 = W.row(G(c.triangle, 1)), w2 = W.row(G(c.triangle, 2));
        const Vec3 nt = (w1 - w0).cross(w2 - w0).normalized();
        const Vec3 pe = X.row(end);
        const double d = (pe - w0).dot(nt);
        if (d >= 0) continue;
        const Vec3 goal = pe + (body.offset - d) * nt;
        contacts.add({a * nv + b, Eigen::Vector3i(end, -1, -1), Vec3(1, 0, 0), goal, body.offset - d});
        break;
      }
    }
  }
  return count;
}

int body_edges_through_garment(const MatX3& X, const MatX3i& F, const std::vector<char>* test,
                               const MatX3& face_out, const EdgeContactBody& body,
                               std::vector<EdgeContact>& out, std::vector<double>* clearance) {
  const TriangleBvh& bvh = body.inside.bvh();
  const MatX3& W = bvh.positions();
  const MatX3i& G = bvh.triangles();
  const long long nv = X.rows();
  ContactSet contacts(out);
  std::vector<int> near;
  std::vector<std::pair<int, int>> crossed;
  std::vector<int> tested_for;   // per body edge (side_edge), the face of G it was last tested with
  if (body.side_edge) tested_for.assign(body.side_edge->size(), -1);
  for (int f = 0; f < F.rows(); ++f) {
    if (test && !(*test)[size_t(f)]) continue;
    const Vec3 x0 = X.row(F(f, 0)), x1 = X.row(F(f, 1)), x2 = X.row(F(f, 2));
    const Vec3 centre = (x0 + x1 + x2) / 3.0;
    const double radius = std::max({(x0 - centre).norm(), (x1 - centre).norm(), (x2 - centre).norm()});
    const double reach = clearance ? kClearanceReach : 0.0;
    bvh.triangles_near(centre, radius + reach, near);
    const Vec3 nout = face_out.row(f);
    double clear = reach;
    bool crossed_here = false;
    for (int t : near)
      for (int k = 0; k < 3 && body.tested(t); ++k) {
        if (body.side_edge) {
          int& last = tested_for[size_t((*body.side_edge)[3 * size_t(t) + k])];
          if (last == f) continue;
          last = f;
        }
        const int i = std::min(G(t, k), G(t, (k + 1) % 3)), j = std::max(G(t, k), G(t, (k + 1) % 3));
        const Vec3 p = W.row(i), q = W.row(j);
        double u;
        if (!crossing_or_clearance(p, q, x0, x1, x2, u, clearance && !crossed_here ? &clear : nullptr)) continue;
        crossed_here = true;
        crossed.push_back({i, j});
        if (!(nout.squaredNorm() > 0.5)) continue;
        const double dp = (p - x0).dot(nout), dq = (q - x0).dot(nout);
        const Vec3 outer = dp > dq ? p : q;
        const double poke = std::max(dp, dq);
        // Not a feature through G: a part of the body inside another (the cloth between them
        // is the vertex tests'), or a limb beyond a hem.
        if (poke > kMaxPoke || body.inside.signed_distance(outer) < -body.offset) continue;
        Vec3 at, bary;
        closest_point_on_triangle(p + u * (q - p), x0, x1, x2, at, bary);
        const double need = poke + body.offset;
        contacts.add({nv * nv + f, Eigen::Vector3i(F(f, 0), F(f, 1), F(f, 2)), bary, at + need * nout, need});
      }
    if (clearance) (*clearance)[size_t(f)] = crossed_here ? 0.0 : clear;
  }
  std::sort(crossed.begin(), crossed.end());
  return int(std::unique(crossed.begin(), crossed.end()) - crossed.begin());
}

// What may cross at X, from the signed distances where detect_inside last tested (they bound
// those at X: 1-Lipschitz). Edges of G: both ends within an edge length of the body (a point of
// the edge on it is within t L of one end and (1 - t) L of the other). Faces of G that a body
// edge may cross: a point of a body edge lies within half the edge of the body's surface, a
// point of a face within its longest side of a vertex.
void LocalAdjuster::near_body(const AdjustState& s, const MatX3& X, std::vector<char>& edges,
                              std::vector<char>& faces) const {
  edges.assign(s.garment_edges.size(), 1);
  faces.assign(size_t(F_.rows()), 1);
  if (s.last_sd.size() != n_) return;
  VecX lower(n_);
  for (int i = 0; i < n_; ++i) lower[i] = s.last_sd[i] - (X.row(i) - s.last_x.row(i)).norm();
  for (size_t e = 0; e < edges.size(); ++e) {
    const int a = s.garment_edges[e][0], b = s.garment_edges[e][1];
    edges[e] = lower[a] + lower[b] <= (X.row(a) - X.row(b)).norm() + 1e-9;
  }
  for (int f = 0; f < F_.rows(); ++f) {
    double side = 0, sd = lower[F_(f, 0)];
    for (int k = 0; k < 3; ++k) {
      side = std::max(side, (X.row(F_(f, k)) - X.row(F_(f, (k + 1) % 3))).norm());
      sd = std::min(sd, lower[F_(f, k)]);
    }
    faces[size_t(f)] = sd - side <= 0.5 * s.longest_body_edge + 1e-9;
  }
}

// Of the edges and faces flagged, those that G's move since the last edge tests cannot have
// taken across the body: their clearance less the farthest move of their vertices is left.
void LocalAdjuster::skip_apart(AdjustState& s, const MatX3& X, std::vector<char>& edges,
                               std::vector<char>& faces) const {
  if (s.edge_clearance.size() != s.garment_edges.size() || s.clearance_at.rows() != n_) {
    s.edge_clearance.assign(s.garment_edges.size(), 0.0);
    s.face_clearance.assign(size_t(F_.rows()), 0.0);
    s.clearance_at = X;
    return;
  }
  VecX step(n_);
  for (int i = 0; i < n_; ++i) step[i] = (X.row(i) - s.clearance_at.row(i)).norm();
  s.clearance_at = X;
  for (size_t e = 0; e < edges.size(); ++e) {
    double& c = s.edge_clearance[e];
    c -= std::max(step[s.garment_edges[e][0]], step[s.garment_edges[e][1]]);
    if (c > 0) edges[e] = 0;
  }
  for (int f = 0; f < F_.rows(); ++f) {
    double& c = s.face_clearance[size_t(f)];
    c -= std::max({step[F_(f, 0)], step[F_(f, 1)], step[F_(f, 2)]});
    if (c > 0) faces[size_t(f)] = 0;
  }
}

// Both edge tests at X over the edges and faces flagged (skip_apart's), their clearances kept
// unless !keep_clearance (then those tested are tested again next time). Returns the crossings
// of both kinds, body_edges those of the body's edges.
int LocalAdjuster::edges_through_body(const AdjustCall& call, AdjustState& s, const MatX3& X,
                                      const std::vector<char>& edges, const std::vector<char>& faces,
                                      std::vector<EdgeContact>& out, int* body_edges, bool keep_clearance) const {
  MatX3 face_out, vertex_out;
  outward_normals(X, F_, s.side, face_out, vertex_out);
  const EdgeContactBody body{call.body_inside, call.body_normals, call.options.offset_m, call.buried_triangles(),
                              &s.body_side_edge};
  const int through = garment_edges_through_body(X, s.garment_edges, &edges, vertex_out, body, out,
                                                 keep_clearance ? &s.edge_clearance : nullptr);
  const int by_body = body_edges_through_garment(X, F_, &faces, face_out, body, out,
                                                 keep_clearance ? &s.face_clearance : nullptr);
  if (body_edges) *body_edges = by_body;
  return through + by_body;
}

// What the edge tests walk, made once per state: G's edges and faces around each vertex, the
// body's longest edge.
void LocalAdjuster::prepare_edge_lists(const AdjustCall& call, AdjustState& s) const {
  if (!s.garment_edges.empty()) return;
  s.garment_edges = mesh_edges(F_);
  const MatX3i& BF = call.body.F;
  s.body_side_edge = side_edge_ids(call.body_inside.bvh().triangles());   // as the tests index them
  for (int t = 0; t < BF.rows(); ++t)
    for (int k = 0; k < 3; ++k)
      s.longest_body_edge =
          std::max(s.longest_body_edge, (call.body.V.row(BF(t, k)) - call.body.V.row(BF(t, (k + 1) % 3))).norm());
  s.face_start.assign(size_t(n_) + 1, 0);
  for (int f = 0; f < F_.rows(); ++f)
    for (int k = 0; k < 3; ++k) ++s.face_start[size_t(F_(f, k)) + 1];
  for (int i = 0; i < n_; ++i) s.face_start[size_t(i) + 1] += s.face_start[size_t(i)];
  s.faces.resize(size_t(s.face_start[size_t(n_)]));
  std::vector<int> fill(s.face_start.begin(), s.face_start.end() - 1);
  for (int f = 0; f < F_.rows(); ++f)
    for (int k = 0; k < 3; ++k) s.faces[size_t(fill[size_t(F_(f, k))]++)] = f;
}

// Edge contacts at X, for a pass whose vertex tests found nothing: the cloth is off the body
// at its vertices, and what still crosses lies between them. Uses the garment BVH and face
// normals as detect_outside left them (at X). keep_clearance: see edges_through_body.
void LocalAdjuster::detect_edge_contacts(const AdjustCall& call, AdjustState& s, const MatX3& X,
                                         bool keep_clearance) const {
  LapTimer timer;
  Detections& found = s.found;
  found.edge.clear();
  found.edge_count = 0;
  prepare_edge_lists(call, s);
  std::vector<char> test, faces;
  near_body(s, X, test, faces);
  skip_apart(s, X, test, faces);
  found.edge_count = edges_through_body(call, s, X, test, faces, found.edge, &found.body_edge_count, keep_clearance);
  found.edges_tested = true;
  timer.lap(call.report.ms_edge);
}

// Each contact a constraint, pulled harder while it persists (as penetrations are).
void LocalAdjuster::add_edge_constraints(const AdjustCall& call, AdjustState& s) const {
  for (const EdgeContact& c : s.found.edge) {
    const auto [at, fresh] = s.edge_of.try_emplace(c.key, int(s.edge.size()));
    if (fresh) {
      s.edge.push_back({c.vertex, c.weight, c.target, call.options.penetration_weight});
    } else {
      SurfaceConstraint& k = s.edge[size_t(at->second)];
      k = {c.vertex, c.weight, c.target, std::min(kEdgeGrowth * k.lambda, kMaxEdgeWeight)};
    }
  }
  call.report.edge_constraints = int(s.edge.size());
}

// Whether the segment p -> q crosses a triangle of the BVH's mesh (as docs/metrics.md counts).
static bool edge_crosses(const Vec3& p, const Vec3& q, const TriangleBvh& bvh, const char* skip,
                         std::vector<int>& near) {
  const MatX3& W = bvh.positions();
  const MatX3i& G = bvh.triangles();
  bvh.triangles_near(0.5 * (p + q), 0.5 * (q - p).norm(), near);
  for (int t : near) {
    double s;
    if ((!skip || !skip[t]) && segment_crosses_triangle(p, q, W.row(G(t, 0)), W.row(G(t, 1)), W.row(G(t, 2)), s))
      return true;
  }
  return false;
}

// Moves the points of G a contact names by the move it needs (all its vertices by one step, at
// most kMaxSettleStep) unless that turns a face around them over, takes one of them into the
// body (where two parts of the body overlap, out of one is into the other), or leaves more of
// their edges through the body or through G than before: the final step never makes what the
// vertex tests, the fold counts and the self-crossings measure worse. Marks what moved.
bool LocalAdjuster::settle_move(const AdjustCall& call, const AdjustState& s, const EdgeContact& c, MatX3& X,
                                std::vector<char>& moved) const {
  Vec3 point = Vec3::Zero();
  int group[3], count = 0;
  for (int k = 0; k < 3; ++k)
    if (c.vertex[k] >= 0) {
      point += c.weight[k] * X.row(c.vertex[k]).transpose();
      if (c.weight[k] > 0) group[count++] = c.vertex[k];
    }
  Vec3 step = c.target - point;
  if (step.norm() > kMaxSettleStep) step *= kMaxSettleStep / step.norm();
  const TriangleBvh& bvh = call.body_inside.bvh();
  std::vector<int> near;
  // The faces around the group, their normals, and their edges through the body, before.
  std::vector<int> faces;
  for (int g = 0; g < count; ++g)
    for (int k = s.face_start[size_t(group[g])]; k < s.face_start[size_t(group[g]) + 1]; ++k)
      faces.push_back(s.faces[size_t(k)]);
  std::sort(faces.begin(), faces.end());
  faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
  auto normal = [&](int f) {
    const Vec3 a = X.row(F_(f, 0)), b = X.row(F_(f, 1)), d = X.row(F_(f, 2));
    return Vec3((b - a).cross(d - a));
  };
  auto crossings = [&] {
    int n = 0;
    for (int f : faces)
      for (int k = 0; k < 3; ++k)
        n += edge_crosses(X.row(F_(f, k)), X.row(F_(f, (k + 1) % 3)), bvh, call.buried_triangles(), near);
    return n;   // an inner edge twice: same weight before and after
  };
  // ... and through G itself (G's BVH as the round began: its boxes widened by the step).
  const TriangleBvh& own = s.garment_bvh;
  auto own_crossings = [&] {
    int n = 0;
    for (int f : faces)
      for (int k = 0; k < 3; ++k) {
        const int i = F_(f, k), j = F_(f, (k + 1) % 3);
        const Vec3 p = X.row(i), q = X.row(j);
        own.triangles_near(0.5 * (p + q), 0.5 * (q - p).norm() + 2 * kMaxSettleStep, near);
        for (int t : near) {
          if (F_(t, 0) == i || F_(t, 1) == i || F_(t, 2) == i || F_(t, 0) == j || F_(t, 1) == j || F_(t, 2) == j)
            continue;
          double u;
          n += segment_crosses_triangle(p, q, X.row(F_(t, 0)), X.row(F_(t, 1)), X.row(F_(t, 2)), u);
        }
      }
    return n;
  };
  std::vector<Vec3> before_normal;
  for (int f : faces) before_normal.push_back(normal(f));
  const int before = crossings(), own_before = own_crossings();
  std::vector<Vec3> from(static_cast<size_t>(count));
  bool ok = true;
  for (int g = 0; g < count; ++g) {
    from[size_t(g)] = X.row(group[g]);
    const double sd = call.body_inside.signed_distance(from[size_t(g)]);
    ok = ok && call.body_inside.signed_distance(from[size_t(g)] + step) >= std::min(0.0, sd);
  }
  if (!ok) return false;
  for (int g = 0; g < count; ++g) X.row(group[g]) += step.transpose();
  for (size_t i = 0; i < faces.size() && ok; ++i) ok = normal(faces[i]).dot(before_normal[i]) > 0;
  // A body edge through a face leaves no edge of G through the body: its move may keep that count.
  const bool through_face = c.key >= (long long)n_ * n_;
  if (ok) {
    const int after = crossings();
    ok = (through_face ? after <= before : after < before) && own_crossings() <= own_before;
  }
  if (!ok) {
    for (int g = 0; g < count; ++g) X.row(group[g]) = from[size_t(g)].transpose();
    return false;
  }
  for (int g = 0; g < count; ++g) moved[size_t(group[g])] = 1;
  return true;
}

// The guaranteed step after the last solve: what still crosses is moved out directly, contact
// by contact (settle_move), and what that touched is tested again, until nothing crosses, no
// move helps, or kSettleRounds.
MatX3 LocalAdjuster::settle_edge_contacts(const AdjustCall& call, AdjustState& s, MatX3 X) const {
  // The last pass tested these very positions and nothing crossed: the same test again would
  // find nothing (most fits and edits end so).
  if (s.found.edges_tested && s.found.edge_count == 0 && s.detected_at.rows() == X.rows() && s.detected_at == X)
    return X;
  LapTimer timer;
  prepare_edge_lists(call, s);
  std::vector<char> test, faces, moved;
  near_body(s, X, test, faces);
  std::vector<EdgeContact> contacts;
  AdjustReport& rep = call.report;
  for (int round = 0;; ++round) {
    s.garment_bvh.refit(X);
    contacts.clear();
    skip_apart(s, X, test, faces);
    const int crossings = edges_through_body(call, s, X, test, faces, contacts, nullptr);
    if (round == 0) rep.edge_crossings_before_settle = crossings;
    if (contacts.empty() || round == kSettleRounds) break;
    // The largest moves first: a small one next to them may no longer be needed.
    std::sort(contacts.begin(), contacts.end(),
              [](const EdgeContact& x, const EdgeContact& y) { return x.move > y.move; });
    moved.assign(size_t(n_), 0);
    int moves = 0;
    for (const EdgeContact& c : contacts) moves += settle_move(call, s, c, X, moved);
    if (moves == 0) break;
    rep.edge_settle_rounds = round + 1;
    rep.edge_vertices_settled += moves;
    // Only edges with a moved end can newly cross the body, and faces with a moved corner.
    for (size_t e = 0; e < test.size(); ++e)
      test[e] = moved[size_t(s.garment_edges[e][0])] || moved[size_t(s.garment_edges[e][1])];
    for (int f = 0; f < F_.rows(); ++f)
      faces[size_t(f)] = moved[size_t(F_(f, 0))] || moved[size_t(F_(f, 1))] || moved[size_t(F_(f, 2))];
  }
  // What is left, over all edges, where anything moved.
  if (rep.edge_settle_rounds == 0) {
    rep.edge_crossings_left = rep.edge_crossings_before_settle;
    timer.lap(rep.ms_edge);
    return X;
  }
  near_body(s, X, test, faces);
  skip_apart(s, X, test, faces);
  contacts.clear();
  rep.edge_crossings_left = edges_through_body(call, s, X, test, faces, contacts, nullptr);
  timer.lap(rep.ms_edge);
  return X;
}

}  // namespace gf
