#include "report.h"

#include <cmath>
#include <sstream>

namespace gf {

namespace {

void append_metrics_json(std::ostream& out, const FitMetrics& m) {
  out << "{\"garment_inside_body\":" << m.garment_inside_body
      << ",\"body_outside_garment\":" << m.body_outside_garment
      << ",\"body_covered_vertices\":" << m.body_covered_vertices
      << ",\"body_poking_through\":" << m.body_poking_through
      << ",\"edge_strain_mean\":" << m.edge_strain_mean
      << ",\"edge_strain_p95\":" << m.edge_strain_p95
      << ",\"flipped_faces\":" << m.flipped_faces << ",\"flipped_faces_local\":" << m.flipped_faces_local
      << ",\"body_crossing_edges\":" << m.body_crossing_edges
      << ",\"body_crossing_edges_buried\":" << m.body_crossing_edges_buried
      << ",\"body_buried_vertices\":" << m.body_buried_vertices
      << ",\"self_crossing_edges_new\":" << m.self_crossing_edges_new << ",\"gap_median_mm\":" << m.gap_median_mm
      << ",\"loading_contact_mm\":" << m.loading_contact_mm
      << ",\"loading_vertices\":" << m.loading_vertices << "}";
}

void append_json_number(std::ostringstream& out, double v) {
  if (std::isfinite(v)) out << v; else out << "null";
}

void append_map(std::ostringstream& out, const std::map<std::string, double>& values) {
  bool first = true;
  for (const auto& [k, v] : values) {
    out << (first ? "" : ",") << '"' << k << "\":";
    append_json_number(out, v);
    first = false;
  }
}

void append_drape_json(std::ostringstream& out, const FitReportParts& parts) {
  const DrapeReport& d = *parts.drape;
  const DrapeOptions o;
  out << ",\"drape\":{\"steps\":" << d.steps << ",\"ms\":" << d.ms << ",\"max_step_ms\":" << d.max_step_ms
      << ",\"precompute_ms\":" << d.precompute_ms << ",\"at_rest\":" << (d.at_rest ? "true" : "false")
      << ",\"residual_speed_m_s\":" << d.residual_speed_m_s
      << ",\"residual_motion_mm\":" << d.residual_motion_m * 1000
      << ",\"kinetic_energy_j\":" << d.kinetic_energy_j
      << ",\"rest_speed_m_s\":" << o.rest_speed_m_s << ",\"rest_kinetic_j\":" << o.rest_kinetic_j
      << ",\"step_cap\":" << parts.drape_step_cap << ",\"time_cap_ms\":" << parts.drape_time_cap_ms
      << ",\"body_crossing_edges_before\":" << d.body_crossing_edges_before
      << ",\"body_crossing_edges_after\":" << d.body_crossing_edges_after
      << ",\"self_crossing_edges_before\":" << d.self_crossing_edges_before
      << ",\"self_crossing_edges_after\":" << d.self_crossing_edges_after
      << ",\"vertices_inside_before\":" << d.vertices_inside_before
      << ",\"vertices_inside_after\":" << d.vertices_inside_after
      << ",\"moves_taken_back\":" << d.moves_taken_back
      << ",\"moves_taken_back_self\":" << d.moves_taken_back_self
      << ",\"solve_ms\":" << d.solve_ms << ",\"contact_ms\":" << d.contact_ms
      << ",\"body_guard_ms\":" << d.body_guard_ms << ",\"self_guard_ms\":" << d.self_guard_ms
      << ",\"factor_nonzeros\":" << d.factor_nonzeros
      << ",\"bending_in_matrix\":" << (d.bending_in_matrix ? "true" : "false")
      << ",\"metrics_before\":";
  append_metrics_json(out, *parts.drape_metrics_before);
  out << "}";
}

}  // namespace

std::string metrics_json(const FitMetrics& metrics) {
  std::ostringstream out;
  out.precision(6);
  append_metrics_json(out, metrics);
  return out.str();
}

std::string report_json(const FitReportParts& parts) {
  std::ostringstream out;
  out.precision(6);
  out << "{\"timings_ms\":{";
  if (parts.timings_ms) append_map(out, *parts.timings_ms);
  out << "},\"counts\":{";
  if (parts.counts) append_map(out, *parts.counts);
  out << "}";
  if (parts.metrics) {
    out << ",\"metrics\":";
    append_metrics_json(out, *parts.metrics);
  }
  if (parts.drape) append_drape_json(out, parts);
  if (parts.garment_skeleton_confidence) {
    const std::vector<double>& confidence = *parts.garment_skeleton_confidence;
    int covered = 0;
    for (const double c : confidence) covered += c >= 0.5;
    out << ",\"garment_skeleton\":{\"covered_joints\":" << covered << ",\"confidence\":[";
    for (size_t i = 0; i < confidence.size(); ++i)
      out << (i ? "," : "") << std::round(confidence[i] * 100) / 100;
    out << "]}";
  }
  if (parts.girths && !parts.girths->empty()) {
    out << ",\"girths\":[";
    for (size_t i = 0; i < parts.girths->size(); ++i) {
      const auto& g = (*parts.girths)[i];
      out << (i ? "," : "") << "{\"body_cm\":" << g.body_m * 100 << ",\"before_cm\":"
          << g.before_m * 100 << ",\"after_cm\":" << g.after_m * 100 << ",\"target_cm\":"
          << g.target_m * 100 << "}";
    }
    out << "]";
  }
  out << ",\"warnings\":[";
  for (size_t i = 0; i < parts.warnings.size(); ++i) {
    out << (i ? "," : "") << '"';
    for (const char ch : parts.warnings[i]) {
      if (ch == '"' || ch == '\\') out << '\\';
      if (ch >= 0 && ch < 0x20) continue;
      out << ch;
    }
    out << '"';
  }
  out << "],\"stages_done\":" << parts.stages_done << "}";
  return out.str();
}

}  // namespace gf
