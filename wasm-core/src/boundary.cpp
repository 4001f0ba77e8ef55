// The one boundary between the core and JavaScript: plain extern "C" functions over typed
// arrays, opaque integer handles for sessions, and status codes (0 = ok) with the message of
// the last failure in gf_last_error(). No exception crosses it. The TypeScript side of this
// contract is web/src/core/core.ts and garment_fit_core.d.mts: scripts/check-core.mjs (npm run
// check:core) checks them against the status and stage enums and the exports here.
#include <cstdint>
#include <memory>
#include <new>
#include <string>
#include <vector>

#include "fit.h"

#ifdef __EMSCRIPTEN__
#include <emscripten/emscripten.h>
#define GF_EXPORT extern "C" EMSCRIPTEN_KEEPALIVE
#else
#define GF_EXPORT extern "C"
#endif

namespace {

std::vector<std::unique_ptr<gf::Fitter>> g_sessions;  // handle h is g_sessions[h - 1]
std::string g_last_error;
std::string g_report;
std::string g_measured;

gf::Fitter& session(int h) {
  if (h <= 0 || h > int(g_sessions.size()) || !g_sessions[h - 1])
    throw gf::Error(gf::Status::invalid_argument, "invalid session handle " + std::to_string(h));
  return *g_sessions[h - 1];
}

// Runs f, turning any exception into a status code and a message.
template <class F>
int guarded(F&& f) {
  try {
    f();
    g_last_error.clear();
    return 0;
  } catch (const gf::Error& e) {
    g_last_error = e.what();
    return int(e.status);
  } catch (const std::bad_alloc&) {
    g_last_error = "out of memory";
    return int(gf::Status::out_of_memory);
  } catch (const std::exception& e) {
    g_last_error = std::string("internal error: ") + e.what();
    return int(gf::Status::internal);
  } catch (...) {
    g_last_error = "internal error";
    return int(gf::Status::internal);
  }
}

gf::MatX3 positions(const double* xyz, int n) {
  if (n < 0 || (n > 0 && !xyz)) throw gf::Error(gf::Status::invalid_argument, "missing positions");
  return Eigen::Map<const gf::MatX3>(xyz, n, 3);
}

gf::TriMesh mesh(const double* V, int nv, const uint32_t* F, int nf) {
  if (nf < 0 || (nf > 0 && !F)) throw gf::Error(gf::Status::invalid_argument, "missing faces");
  gf::TriMesh m;
  m.V = positions(V, nv);
  m.F.resize(nf, 3);
  for (int i = 0; i < 3 * nf; ++i) {
    if (F[i] >= uint32_t(nv))
      throw gf::Error(gf::Status::invalid_argument,
                      "face " + std::to_string(i / 3) + " refers to vertex " +
                          std::to_string(F[i]) + " of " + std::to_string(nv));
    m.F.data()[i] = int(F[i]);
  }
  return m;
}

std::vector<std::string> split_lines(const char* s) {
  std::vector<std::string> out;
  if (!s || !*s) return out;
  std::string cur;
  for (; *s; ++s) {
    if (*s == '\n') out.push_back(cur), cur.clear();
    else cur += *s;
  }
  out.push_back(cur);
  return out;
}

}  // namespace

GF_EXPORT const char* gf_last_error() { return g_last_error.c_str(); }

GF_EXPORT int gf_session_create() {
  int h = 0;
  guarded([&] {
    g_sessions.push_back(std::make_unique<gf::Fitter>());
    h = int(g_sessions.size());
  });
  return h;
}

GF_EXPORT void gf_session_destroy(int h) {
  if (h > 0 && h <= int(g_sessions.size())) g_sessions[h - 1].reset();
}

GF_EXPORT int gf_set_body(int h, const double* V, int nv, const uint32_t* F, int nf) {
  return guarded([&] { session(h).set_body(mesh(V, nv, F, nf)); });
}

// rotation: 4 per joint (x, y, z, w), each bone's rotation from its rest pose, or null.
GF_EXPORT int gf_set_body_skeleton(int h, const int32_t* parent, const double* head,
                                   const double* tail, int nj, const char* names,
                                   const double* rotation) {
  return guarded([&] {
    gf::Skeleton s;
    if (nj > 0 && !parent) throw gf::Error(gf::Status::invalid_argument, "missing parents");
    s.parent.assign(parent, parent + std::max(nj, 0));
    s.head = positions(head, nj);
    s.tail = positions(tail, nj);
    s.names = split_lines(names);
    if (!s.names.empty() && int(s.names.size()) != nj)
      throw gf::Error(gf::Status::invalid_argument, "skeleton names do not match the joint count");
    for (int j = 0; rotation && j < nj; ++j) {
      const double* q = rotation + 4 * j;
      s.rotation.emplace_back(q[3], q[0], q[1], q[2]);
    }
    session(h).set_body_skeleton(std::move(s));
  });
}

GF_EXPORT int gf_add_under_layer(int h, const double* V, int nv, const uint32_t* F, int nf) {
  return guarded([&] { session(h).add_under_layer(mesh(V, nv, F, nf)); });
}

GF_EXPORT int gf_clear_under_layers(int h) {
  return guarded([&] { session(h).clear_under_layers(); });
}

GF_EXPORT int gf_set_garment(int h, const double* V, int nv, const uint32_t* F, int nf) {
  return guarded([&] { session(h).set_garment(mesh(V, nv, F, nf)); });
}

GF_EXPORT int gf_set_garment_skeleton(int h, const double* head, const double* tail, int nj) {
  return guarded([&] { session(h).set_garment_skeleton(positions(head, nj), positions(tail, nj)); });
}

// rest_head/rest_tail: the body skeleton in its rest pose (nj joints), or both null.
// rest_body (nv vertices, or null): the body in the rest pose of rest_head/rest_tail.
GF_EXPORT int gf_auto_garment_skeleton(int h, const double* rest_head, const double* rest_tail,
                                       int nj, const double* rest_body, int nv) {
  return guarded([&] {
    const gf::MatX3 head = rest_head ? positions(rest_head, nj) : gf::MatX3();
    const gf::MatX3 tail = rest_tail ? positions(rest_tail, nj) : gf::MatX3();
    const gf::MatX3 body = rest_body ? positions(rest_body, nv) : gf::MatX3();
    session(h).auto_garment_skeleton(rest_head ? &head : nullptr, rest_tail ? &tail : nullptr,
                                     rest_body ? &body : nullptr);
  });
}

GF_EXPORT int gf_embed_garment_skeleton(int h, const double* head, const double* tail, int nj,
                                        const double* view) {
  return guarded([&] {
    if (!view) throw gf::Error(gf::Status::invalid_argument, "missing view direction");
    session(h).embed_garment_skeleton(positions(head, nj), positions(tail, nj),
                                      gf::Vec3(view[0], view[1], view[2]));
  });
}

// Writes the current garment skeleton; constrained[i] = 1 where joint i's line hit the garment.
GF_EXPORT int gf_get_garment_skeleton(int h, double* head, double* tail, uint8_t* constrained,
                                      int nj) {
  return guarded([&] {
    gf::Fitter& f = session(h);
    const gf::Skeleton& s = f.garment_skeleton();
    if (nj != s.size()) throw gf::Error(gf::Status::invalid_argument, "joint count mismatch");
    Eigen::Map<gf::MatX3>(head, nj, 3) = s.head;
    Eigen::Map<gf::MatX3>(tail, nj, 3) = s.tail;
    const auto& c = f.constrained_joints();
    for (int i = 0; i < nj; ++i) constrained[i] = i < int(c.size()) && c[i] ? 1 : 0;
  });
}

GF_EXPORT int gf_set_regions(int h, const double* t, int nv) {
  return guarded([&] {
    if (nv > 0 && !t) throw gf::Error(gf::Status::invalid_argument, "missing region values");
    session(h).set_regions(nv > 0 ? gf::VecX(Eigen::Map<const gf::VecX>(t, nv)) : gf::VecX());
  });
}

GF_EXPORT int gf_get_regions(int h, double* t, int nv) {
  return guarded([&] {
    const gf::VecX& r = session(h).region_t();
    if (nv != r.size()) throw gf::Error(gf::Status::invalid_argument, "vertex count mismatch");
    Eigen::Map<gf::VecX>(t, nv) = r;
  });
}

GF_EXPORT int gf_set_option(int h, const char* name, double value) {
  return guarded([&] { session(h).set_option(name ? name : "", value); });
}

// count girths; planes: 6 per girth (point, normal); kinds: 0 none, 1 length, 2 ease,
// 3 control points; values in metres; controls: 3 * ncontrol per girth (kind 3 only).
GF_EXPORT int gf_set_girths(int h, const double* planes, const int32_t* kinds,
                            const double* values, const double* controls, int ncontrol,
                            int count) {
  return guarded([&] {
    std::vector<gf::GirthTarget> girths(std::max(count, 0));
    for (int i = 0; i < count; ++i) {
      gf::GirthTarget& g = girths[i];
      g.plane.point = gf::Vec3(planes[6 * i], planes[6 * i + 1], planes[6 * i + 2]);
      g.plane.normal = gf::Vec3(planes[6 * i + 3], planes[6 * i + 4], planes[6 * i + 5]);
      if (kinds[i] < 0 || kinds[i] > 3)
        throw gf::Error(gf::Status::invalid_argument, "unknown girth target kind");
      g.kind = gf::GirthTarget::Kind(kinds[i]);
      g.value_m = values[i];
      if (g.kind == gf::GirthTarget::control_points) {
        if (!controls || ncontrol < 4)
          throw gf::Error(gf::Status::invalid_argument, "girth control points missing");
        g.control = positions(controls + size_t(3) * ncontrol * i, ncontrol);
      }
    }
    session(h).set_girths(std::move(girths));
  });
}

// The girth curve of the current result in a plane: control points (3 * ncontrol) and
// lengths[0] = garment girth (m), lengths[1] = body girth in the same plane (m).
GF_EXPORT int gf_girth_curve(int h, const double* plane, int ncontrol, double* control,
                             double* lengths) {
  return guarded([&] {
    gf::Plane p{gf::Vec3(plane[0], plane[1], plane[2]), gf::Vec3(plane[3], plane[4], plane[5])};
    const gf::GirthCurve c = session(h).girth_curve(p, ncontrol, &lengths[0], &lengths[1]);
    if (c.control.rows() != ncontrol)
      throw gf::Error(gf::Status::internal, "girth curve has an unexpected size");
    Eigen::Map<gf::MatX3>(control, ncontrol, 3) = c.control;
  });
}

// stage: a gf::Stage by number (fit.h; adjust covers penetrations and ease).
GF_EXPORT int gf_run(int h, int stage) {
  return guarded([&] {
    if (stage < int(gf::Stage::prepare) || stage > int(gf::Stage::metrics))
      throw gf::Error(gf::Status::invalid_argument, "unknown stage");
    session(h).run(gf::Stage(stage));
  });
}

GF_EXPORT int gf_garment_vertex_count(int h) {
  int n = -1;
  guarded([&] { n = session(h).garment_vertex_count(); });
  return n;
}

GF_EXPORT int gf_get_result(int h, double* V, int nv) {
  return guarded([&] {
    const gf::MatX3& r = session(h).result();
    if (r.rows() != nv)
      throw gf::Error(gf::Status::not_ready, "no fitted result yet (run a stage first)");
    Eigen::Map<gf::MatX3>(V, nv, 3) = r;
  });
}

// Skin weights of the result (nv garment vertices, 4 joints and 4 weights each) from the
// body's (nb vertices, 4 each): the fitted garment on the body's rig.
GF_EXPORT int gf_skin_weights(int h, const int32_t* body_joint, const double* body_weight, int nb,
                              int32_t* joint, double* weight, int nv) {
  return guarded([&] {
    if (nb < 0 || (nb > 0 && (!body_joint || !body_weight)))
      throw gf::Error(gf::Status::invalid_argument, "missing body skin weights");
    gf::SkinWeights body{Eigen::Map<const gf::MatX4i>(body_joint, nb, 4),
                         Eigen::Map<const gf::MatX4>(body_weight, nb, 4)};
    const gf::SkinWeights w = session(h).skin_weights(body);
    if (w.joint.rows() != nv)
      throw gf::Error(gf::Status::invalid_argument, "the garment has a different vertex count");
    Eigen::Map<gf::MatX4i>(joint, nv, 4) = w.joint;
    Eigen::Map<gf::MatX4>(weight, nv, 4) = w.weight;
  });
}

// The metrics (docs/metrics.md) of garment positions V (input vertex order) on the session's body;
// gf_measured_json() then gives them as JSON, valid until the next call.
GF_EXPORT int gf_measure(int h, const double* V, int nv) {
  return guarded([&] { g_measured = session(h).measure_json(positions(V, nv)); });
}

GF_EXPORT const char* gf_measured_json() { return g_measured.c_str(); }

// JSON report of the session (timings_ms, counts, metrics); valid until the next call.
GF_EXPORT const char* gf_report_json(int h) {
  if (guarded([&] { g_report = session(h).report_json(); }) != 0) g_report = "{}";
  return g_report.c_str();
}

// Confidence (0..1) of each joint of the automatic garment skeleton (garment_skeleton.h): how
// surely the garment surrounds it. All -1 when the skeleton was given or dragged by hand.
GF_EXPORT int gf_get_garment_skeleton_confidence(int h, double* confidence, int nj) {
  return guarded([&] {
    gf::Fitter& f = session(h);
    if (nj != f.garment_skeleton().size())
      throw gf::Error(gf::Status::invalid_argument, "joint count mismatch");
    const std::vector<double>& c = f.joint_confidence();
    for (int i = 0; i < nj; ++i) confidence[i] = i < int(c.size()) ? c[size_t(i)] : -1.0;
  });
}

// ------------------------------------------------------------------- distance field
// Signed distance of points to a mesh (the body), for the app's heat map of the fitted
// garment: the fit's own InsideTest (inside_test.h) over that mesh, kept under a handle of its
// own, so that the page's worker builds it once per body and queries it after every fit.
// Handles count from 1, apart from the sessions'.

namespace {
std::vector<std::unique_ptr<gf::InsideTest>> g_fields;  // handle h is g_fields[h - 1]

const gf::InsideTest& field(int h) {
  if (h <= 0 || h > int(g_fields.size()) || !g_fields[h - 1])
    throw gf::Error(gf::Status::invalid_argument, "invalid distance field handle " + std::to_string(h));
  return *g_fields[h - 1];
}
}  // namespace

// A distance field over the mesh; returns its handle (> 0), or minus the status on failure.
GF_EXPORT int gf_distance_field_create(const double* V, int nv, const uint32_t* F, int nf) {
  int h = 0;
  const int status = guarded([&] {
    auto f = std::make_unique<gf::InsideTest>(mesh(V, nv, F, nf));
    g_fields.push_back(std::move(f));
    h = int(g_fields.size());
  });
  return status == 0 ? h : -status;
}

GF_EXPORT void gf_distance_field_destroy(int h) {
  if (h > 0 && h <= int(g_fields.size())) g_fields[h - 1].reset();
}

// Signed distance (m, negative inside) of np points P to the field's mesh, into out. A point
// with no surface within cap_m is "far" and gets +cap_m (for the heat map, loose ease), the
// others their distance, so every value lies in [-cap_m, cap_m].
GF_EXPORT int gf_distance_field_query(int h, const double* P, int np, double cap_m, float* out) {
  return guarded([&] {
    const gf::InsideTest& f = field(h);
    if (!(cap_m > 0) || !std::isfinite(cap_m))
      throw gf::Error(gf::Status::invalid_argument, "the distance cap must be positive");
    if (np > 0 && !out) throw gf::Error(gf::Status::invalid_argument, "missing output");
    const gf::MatX3 points = positions(P, np);
    for (int i = 0; i < np; ++i) {
      const gf::Vec3 p = points.row(i).transpose();
      if (f.bvh().closest(p, cap_m).triangle < 0) {
        out[i] = float(cap_m);
        continue;
      }
      out[i] = float(std::clamp(f.signed_distance(p, nullptr, cap_m), -cap_m, cap_m));
    }
  });
}

// ------------------------------------------------------------------- girth curve weights
// The girth curves' closed B-spline (girth.h) evaluated once for the page: the weight of each of
// ncontrol control points at each of nsamples points evenly in parameter, row by row
// (out[s * ncontrol + k]). The curve is linear in its control points, so the page draws a curve
// being dragged, and measures it, by these weights without a B-spline of its own.
GF_EXPORT int gf_girth_curve_weights(int ncontrol, int nsamples, double* out) {
  return guarded([&] {
    if (ncontrol < 4 || nsamples < 1)
      throw gf::Error(gf::Status::invalid_argument, "a girth curve needs at least 4 control points and 1 sample");
    if (!out) throw gf::Error(gf::Status::invalid_argument, "missing output");
    gf::GirthCurve unit;
    unit.control = gf::MatX3::Zero(ncontrol, 3);
    for (int k = 0; k < ncontrol; ++k) {
      unit.control(k, 0) = 1;   // the curve of control point k alone, in x
      const gf::MatX3 s = unit.sample(nsamples);
      for (int j = 0; j < nsamples; ++j) out[size_t(j) * ncontrol + k] = s(j, 0);
      unit.control(k, 0) = 0;
    }
  });
}

// ------------------------------------------------------------------- live drape
// The drape stepped from outside (the app shows the garment settling): started from the
// session's fit, stepped in batches, its positions read after each, then kept as the
// session's result (gf_drape_finish) or dropped for the fit (gf_drape_discard).

GF_EXPORT int gf_drape_start(int h) {
  return guarded([&] { session(h).drape_start(); });
}

// Runs up to `steps` steps or max_ms (whichever first), writes the positions (nv, input vertex
// order) and state[5]: steps so far, done (1: at rest or a cap), at rest (1), the largest
// vertex speed now (m/s), the longest step so far (ms).
GF_EXPORT int gf_drape_step(int h, int steps, double max_ms, double* V, int nv, double* state) {
  return guarded([&] {
    gf::Fitter& f = session(h);
    if (!V || !state) throw gf::Error(gf::Status::invalid_argument, "missing output");
    if (nv != f.garment_vertex_count())
      throw gf::Error(gf::Status::invalid_argument, "the garment has a different vertex count");
    const gf::DrapeReport& r = f.drape_step(steps, max_ms);
    Eigen::Map<gf::MatX3>(V, nv, 3) = f.drape_positions();
    state[0] = r.steps;
    state[1] = f.drape_done() ? 1 : 0;
    state[2] = r.at_rest ? 1 : 0;
    state[3] = r.residual_speed_m_s;
    state[4] = r.max_step_ms;
  });
}

GF_EXPORT int gf_drape_finish(int h) {
  return guarded([&] { session(h).drape_finish(); });
}

GF_EXPORT int gf_drape_discard(int h) {
  return guarded([&] { session(h).drape_discard(); });
}
