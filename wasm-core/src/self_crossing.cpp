#include "self_crossing.h"

#include <algorithm>
#include <cmath>
#include <tuple>
#include <unordered_map>

namespace gf {

namespace {

// Triangles that moved less than this since G's crossings were last found keep their crossings.
constexpr double kStill_m = 1e-6;
// A crossing is undone by the outer layer moving out when the edge lay on one side of the
// triangle at rest within this distance of it.
constexpr double kNestedReach = 0.05;

}  // namespace

void sort_crossings(std::vector<EdgeCrossing>& crossings) {
  auto key = [](const EdgeCrossing& e) { return std::make_tuple(e.a, e.b, e.triangle); };
  std::sort(crossings.begin(), crossings.end(),
            [&](const EdgeCrossing& x, const EdgeCrossing& y) { return key(x) < key(y); });
  crossings.erase(std::unique(crossings.begin(), crossings.end(),
                              [&](const EdgeCrossing& x, const EdgeCrossing& y) { return key(x) == key(y); }),
                  crossings.end());
}

std::vector<EdgeCrossing> self_crossings(const TriangleBvh& bvh, const char* moved) {
  const MatX3& V = bvh.positions();
  const MatX3i& F = bvh.triangles();
  std::vector<std::pair<int, int>> pairs;
  bvh.overlapping_pairs(pairs, moved);
  std::vector<EdgeCrossing> out;
  auto edges_through = [&](int from, int through) {
    const Vec3 a = V.row(F(through, 0)), b = V.row(F(through, 1)), c = V.row(F(through, 2));
    for (int k = 0; k < 3; ++k) {
      int i = F(from, k), j = F(from, (k + 1) % 3);
      if (i > j) std::swap(i, j);
      double t;
      if (segment_crosses_triangle(V.row(i), V.row(j), a, b, c, t)) out.push_back({i, j, through, t});
    }
  };
  for (const auto& [f, g] : pairs) {
    edges_through(f, g);
    edges_through(g, f);
  }
  sort_crossings(out);   // an edge of two triangles is found from both
  return out;
}

void update_self_crossings(const TriangleBvh& bvh, std::vector<EdgeCrossing>& crossings, MatX3& crossings_at) {
  const MatX3& X = bvh.positions();
  const MatX3i& F = bvh.triangles();
  const int n = int(X.rows()), nf = int(F.rows());
  if (crossings_at.rows() != n) {
    crossings = self_crossings(bvh);
  } else {
    std::vector<char> moved(n), moved_face(nf);
    for (int i = 0; i < n; ++i)
      moved[i] = (X.row(i) - crossings_at.row(i)).squaredNorm() > kStill_m * kStill_m;
    for (int f = 0; f < nf; ++f) moved_face[f] = moved[F(f, 0)] || moved[F(f, 1)] || moved[F(f, 2)];
    std::vector<EdgeCrossing> found = self_crossings(bvh, moved_face.data());
    for (const EdgeCrossing& c : crossings)
      if (!moved[c.a] && !moved[c.b] && !moved_face[c.triangle]) found.push_back(c);
    sort_crossings(found);
    crossings.swap(found);
  }
  crossings_at = X;
}

std::vector<CrossingHit> apart_moves(const std::vector<EdgeCrossing>& crossings, const MatX3& X,
                                     const MatX3& rest_V, const MatX3i& F,
                                     const std::vector<double>& side, const MatX3& face_normal,
                                     const std::vector<char>& designed, const InsideTest& body,
                                     double offset_m, int* count) {
  const long long n = X.rows();
  std::vector<CrossingHit> crossing;
  int crossing_count = 0;
  std::unordered_map<long long, std::pair<size_t, double>> hit_of;   // key -> (hit, move)
  auto add = [&](long long key, const Eigen::Vector3i& vertex, const Vec3& weight,
                 const Vec3& target, double move) {
    const auto [found, fresh] = hit_of.try_emplace(key, crossing.size(), move);
    if (fresh) {
      crossing.push_back({key, vertex, weight, target});
    } else if (move > found->second.second) {
      crossing[found->second.first] = {key, vertex, weight, target};
      found->second.second = move;
    }
  };
  for (const EdgeCrossing& c : crossings) {
    const int t = c.triangle;
    if (designed[c.a] || designed[c.b] || designed[F(t, 0)] || designed[F(t, 1)] || designed[F(t, 2)])
      continue;
    // Inside the body (parts of it cutting into each other) the body's fixes rule.
    const Vec3 point = (1 - c.t) * X.row(c.a).transpose() + c.t * X.row(c.b).transpose();
    if (body.signed_distance(point) < 0) continue;
    // Nested at rest: the edge wholly on one side of the triangle, near it. Parts that were
    // apart (a sleeve pressed into the side) have no such order, and are left alone.
    const Vec3 r0 = rest_V.row(F(t, 0)), r1 = rest_V.row(F(t, 1)), r2 = rest_V.row(F(t, 2));
    const Vec3 rest_out = side[size_t(t)] * (r1 - r0).cross(r2 - r0);
    const Vec3 rest_a = rest_V.row(c.a), rest_b = rest_V.row(c.b);
    const double ra = (rest_a - r0).dot(rest_out), rb = (rest_b - r0).dot(rest_out);
    Vec3 cp, bary;
    if (!(ra * rb > 0) || closest_point_on_triangle(0.5 * (rest_a + rest_b), r0, r1, r2, cp, bary) >=
                              kNestedReach * kNestedReach)
      continue;
    const Vec3 nt = face_normal.row(t);
    if (!(nt.squaredNorm() > 0.5)) continue;
    ++crossing_count;
    // p: the end of the edge now on the other side of the triangle than at rest.
    const Vec3 x0 = X.row(F(t, 0)), x1 = X.row(F(t, 1)), x2 = X.row(F(t, 2));
    const bool outer = ra > 0;   // the edge's layer lay outside the triangle's
    const double sa = (X.row(c.a).transpose() - x0).dot(nt);
    const int p = (sa > 0) != outer ? c.a : c.b;
    const Vec3 xp = X.row(p);
    const double need = std::abs((xp - x0).dot(nt)) + offset_m;
    if (outer) {   // p goes back out over the triangle
      add(p, Eigen::Vector3i(p, -1, -1), Vec3(1, 0, 0), xp + need * nt, need);
    } else {       // the triangle's point under p goes out over it
      Vec3 q, qb;
      closest_point_on_triangle(xp, x0, x1, x2, q, qb);
      add(n + (long long)t * n + p, Eigen::Vector3i(F(t, 0), F(t, 1), F(t, 2)), qb, q + need * nt, need);
    }
  }
  if (count) *count = crossing_count;
  return crossing;
}

}  // namespace gf
