// Ease allowance (paper §5.4): girth curves are sections of G by a plane, fitted with closed
// cubic B-splines; a target (edited control points, a length, or an ease over the body's girth
// in the same plane) becomes constraints on the section points (lambda = 5).
#pragma once
#include <vector>

#include "surface_constraint.h"
#include "types.h"

namespace gf {

struct Plane {
  Vec3 point;
  Vec3 normal;   // need not be unit
};

// A point of the section on edge (a, b) of G: p = (1 - s) * V[a] + s * V[b].
struct SectionPoint {
  int a, b;
  double s;
  Vec3 p;
};

// One connected piece of plane ∩ mesh: a closed loop, or an open polyline that ends on the
// mesh's boundary. Oriented counter-clockwise about plane.normal; a closed loop starts at its
// front-most point (largest +Z, in the plane), so that curve parameters are stable as G moves.
struct SectionLoop {
  std::vector<SectionPoint> points;
  bool closed = false;
};

// Every piece of plane ∩ mesh. Vertices exactly on the plane count as on its positive side
// (a consistent perturbation), so each crossed triangle gives exactly one segment; repeated
// points (the plane through a vertex) are dropped.
// \note Throws invalid_argument for a zero normal or face indices out of range.
std::vector<SectionLoop> plane_sections(const TriMesh& mesh, const Plane& plane);

// The loop of plane ∩ G around plane.point: among the loops that wind around it the nearest,
// else the nearest of all (open ones closed by their gap for the winding test). An empty
// vector when the plane misses. Works on any mesh (the body's too).
std::vector<SectionPoint> garment_section(const TriMesh& garment, const Plane& plane);

// Polyline length of a section, the closing segment included when closed.
double section_length_m(const std::vector<SectionPoint>& section, bool closed = true);
// Perimeter of the convex hull of the section points projected into the plane: what a tape
// measure laid around the loop reads (it bridges concavities such as the cleavage).
double convex_hull_length_m(const std::vector<SectionPoint>& section, const Plane& plane);

// Tape-measure girth of the body in the plane: convex_hull_length_m of the body's loop around
// plane.point (0 when the plane misses). The loop's own polyline length, which follows every
// concavity, is section_length_m(garment_section(body, plane)).
double body_girth_m(const TriMesh& body, const Plane& plane);
// Tape-measure girth of what a garment loop wraps: the convex hull of every body loop in the
// plane that lies (mostly) inside `garment_loop` (both thighs inside a skirt, the torso but not
// the arms inside a shirt's body). Falls back to body_girth_m when none does.
double body_girth_inside_m(const TriMesh& body, const Plane& plane,
                           const std::vector<SectionPoint>& garment_loop);

// A closed uniform cubic B-spline. Control point k sits over parameter u = k / n:
// C(k / n) = (P[k-1] + 4 P[k] + P[k+1]) / 6.
struct GirthCurve {
  MatX3 control;           // closed cubic B-spline control points (in the plane)
  double length_m = 0;
  VecX parameter;          // fit_girth_curve: chord-length parameter in [0,1) per section point
  MatX3 sample(int n) const;   // n points evenly in parameter
  Vec3 point_at(double u) const;   // periodic in u, period 1
};
// Least-squares fit of a closed cubic B-spline with `control_points` control points (>= 4) to
// the section points, parameterised by chord length around the closed loop (a tiny bending
// term keeps it well posed for sparse sections). Throws degenerate_input under 3 points.
GirthCurve fit_girth_curve(const std::vector<SectionPoint>& section, int control_points = 16);
// Arc length of the closed B-spline with these control points (Gauss-Legendre per segment).
double girth_curve_length_m(const MatX3& control);

struct GirthTarget {
  Plane plane;
  enum Kind { none, length, ease, control_points } kind = none;
  double value_m = 0;      // target length or ease (girth over the body's), metres
  MatX3 control;           // edited control points (kind == control_points)
};

// Constraints that move the section points onto the target curve: for `length` and `ease` the
// fitted girth curve scaled about its centroid (in the plane) to the target length (for `ease`
// body_girth_inside_m of the garment's loop plus value_m); for `control_points` the curve of
// the edited control points (G's section is fitted with as many control points as were given,
// so that parameters match). Section point j is pulled to the target curve at its own
// parameter, as a SurfaceConstraint on its edge with weights (1 - s, s) (one vertex, weight 1,
// where the plane passes through a vertex).
// \note Throws no_overlap when the plane misses the garment (or, for `ease`, the body).
std::vector<SurfaceConstraint> girth_constraints(const TriMesh& garment, const TriMesh& body,
                                                 const GirthTarget& target,
                                                 double lambda = 5.0);
// The length girth_constraints aims at (for reports and the editor): value_m for `length`,
// body_girth_inside_m + value_m for `ease`, the edited curve's length for `control_points`,
// 0 for `none`. Throws as girth_constraints does.
double girth_target_length_m(const TriMesh& garment, const TriMesh& body,
                             const GirthTarget& target);

}  // namespace gf
