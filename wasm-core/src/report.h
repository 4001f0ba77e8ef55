// The fit's report as JSON (docs/contracts.md, report JSON): timings, counts, metrics, the
// drape, girths and warnings of a Fitter session. Written here, read by web/src/core/core.ts.
#pragma once
#include <map>
#include <string>
#include <vector>

#include "drape.h"
#include "metrics.h"

namespace gf {

// One girth target of the last ease pass (§5.4), in metres.
struct GirthReport {
  double body_m = 0, before_m = 0, after_m = 0, target_m = 0;
};

// What goes into the report; a null pointer leaves its part out.
struct FitReportParts {
  const std::map<std::string, double>* timings_ms = nullptr;
  const std::map<std::string, double>* counts = nullptr;
  const FitMetrics* metrics = nullptr;             // once the metrics stage ran
  const DrapeReport* drape = nullptr;              // when the fit was draped ...
  const FitMetrics* drape_metrics_before = nullptr;   // ... the metrics before it
  int drape_step_cap = 0;
  double drape_time_cap_ms = 0;
  const std::vector<GirthReport>* girths = nullptr;
  std::vector<std::string> warnings;
  int stages_done = 0;
};

std::string report_json(const FitReportParts& parts);
// The metrics alone, as the report's "metrics" object.
std::string metrics_json(const FitMetrics& metrics);

}  // namespace gf
