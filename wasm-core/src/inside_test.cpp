#include "inside_test.h"

#include <algorithm>
#include <cmath>

#include "triangle_geometry.h"

namespace gf {

namespace {

constexpr double kPi = 3.14159265358979323846;

template <class N>
Vec3 box_centre(const N& n) {
  return 0.5 * Vec3(double(n.lo[0]) + n.hi[0], double(n.lo[1]) + n.hi[1], double(n.lo[2]) + n.hi[2]);
}

}  // namespace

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
  int stack[TriangleBvh::kStackSize];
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
