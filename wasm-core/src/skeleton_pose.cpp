#include "skeleton_pose.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace gf {

namespace {

constexpr double kShortBone_m = 0.02;   // no direction of its own: turns with its parent
constexpr double kMapBone_m = 0.03;     // shorter bones (fingers, face) map no points

double segment_distance2(const Vec3& p, const Vec3& a, const Vec3& b) {
  const Vec3 ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0 ? std::clamp((p - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - p).squaredNorm();
}

}  // namespace

SkeletonPose::SkeletonPose(const Skeleton& rest, const Skeleton& posed, bool turns_only)
    : rest_(rest), posed_(posed) {
  const int n = rest.size();
  turn_.assign(size_t(n), Eigen::Matrix3d::Identity());
  shift_.assign(size_t(n), Vec3::Zero());
  for (int b = 0; b < n; ++b) {
    const int p = rest.parent[size_t(b)];
    const Vec3 dr = rest.tail.row(b) - rest.head.row(b), dp = posed.tail.row(b) - posed.head.row(b);
    if (dr.norm() >= kShortBone_m && dp.norm() >= kShortBone_m)
      turn_[size_t(b)] = Quat::FromTwoVectors(dr, dp).toRotationMatrix();
    else if (p >= 0 && p < b)
      turn_[size_t(b)] = turn_[size_t(p)];
    const Vec3 hung = p >= 0 && p < b
                          ? Vec3(turn_[size_t(p)] * (rest.head.row(b) - rest.head.row(p)).transpose() +
                                 posed.head.row(p).transpose())
                          : Vec3(rest.head.row(b).transpose());
    if (!turns_only || p < 0) shift_[size_t(b)] = posed.head.row(b).transpose() - hung;
    if (dp.norm() >= kMapBone_m) long_bones_.push_back(b);
  }
  // Dropped shifts: the posed skeleton is the one the pose builds.
  if (turns_only) posed_ = on(rest).posed_;
}

SkeletonPose SkeletonPose::on(const Skeleton& moved_rest) const {
  SkeletonPose out = *this;
  out.rest_ = moved_rest;
  Skeleton& s = out.posed_;
  s = moved_rest;
  for (int b = 0; b < moved_rest.size(); ++b) {
    const int p = moved_rest.parent[size_t(b)];
    const Vec3 head = moved_rest.head.row(b).transpose();
    const Vec3 hung = p >= 0 && p < b
                          ? Vec3(turn_[size_t(p)] * (head - moved_rest.head.row(p).transpose()) +
                                 s.head.row(p).transpose())
                          : head;
    s.head.row(b) = (hung + shift_[size_t(b)]).transpose();
    s.tail.row(b) = (turn_[size_t(b)] * (moved_rest.tail.row(b).transpose() - head) +
                     s.head.row(b).transpose())
                        .transpose();
  }
  return out;
}

Vec3 SkeletonPose::to_rest(const Vec3& p) const {
  int nearest = -1;
  double best = std::numeric_limits<double>::infinity();
  for (int b : long_bones_) {
    const double d2 = segment_distance2(p, posed_.head.row(b).transpose(), posed_.tail.row(b).transpose());
    if (d2 < best) best = d2, nearest = b;
  }
  if (nearest < 0) return p;
  return turn_[size_t(nearest)].transpose() * (p - posed_.head.row(nearest).transpose()) +
         rest_.head.row(nearest).transpose();
}

}  // namespace gf
