// The Fitter's drape (drape.h): the fit settling under gravity, with the loading regions as
// pins. Either run to the end within a fit (option `drape`, Fitter::drape() in fit.cpp) or
// stepped from outside, so that the app shows it settling live: start, step, read, then keep
// or discard (docs/contracts.md, the C/TypeScript boundary).
#include <chrono>

#include "fit.h"

namespace gf {

namespace {

// A fitted vertex this close to the support takes the loading coefficient there as its pin.
constexpr double kDrapePinReach_m = 0.02;

}  // namespace

std::unique_ptr<Drape> Fitter::new_drape(const DrapeOptions& o) {
  support();
  // The loading regions carry the garment: a vertex lying on the support (within
  // kDrapePinReach_m) is pinned where the fit put it, as strongly as the region's t there.
  const int n = int(adjusted_.rows());
  VecX pins = VecX::Zero(n);
  for (int i = 0; i < n; ++i) {
    const ClosestPoint cp = support_inside_->bvh().closest(adjusted_.row(i), kDrapePinReach_m);
    if (cp.triangle < 0) continue;
    for (int k = 0; k < 3; ++k) pins[i] += cp.bary[k] * support_t_[support_.F(cp.triangle, k)];
  }
  auto d = std::make_unique<Drape>();
  d->precompute(welded_.mesh, pins, support_inside_.get(), o);
  d->start(adjusted_);
  counts_["drape_pinned_vertices"] = double((pins.array() > 0).count());
  return d;
}

void Fitter::keep_drape(const Drape& d) {
  drape_report_ = d.report();
  draped_ = d.positions();
  drape_metrics_before_ = measure_fit(garment_, unweld(welded_, adjusted_), support_, *support_inside_,
                                      support_t_, &designed_garment(), &support_outer_);
  built(Step::drape);
}

Drape& Fitter::live_drape() const {
  if (!live_drape_) throw Error(Status::not_ready, "no drape was started (start one after a fit)");
  return *live_drape_;
}

void Fitter::drape_start() {
  if (dirty(Step::adjust)) run(Stage::adjust);
  live_drape_.reset();
  DrapeOptions o;
  o.max_steps = options_.drape_steps;
  o.max_time_ms = options_.drape_time_ms;
  live_drape_ = new_drape(o);
}

const DrapeReport& Fitter::drape_step(int steps, double max_ms) {
  Drape& d = live_drape();
  if (steps < 1 || !(max_ms > 0))
    throw Error(Status::invalid_argument, "a drape step needs at least one step and a positive time");
  const auto t0 = std::chrono::steady_clock::now();
  for (int i = 0; i < steps && !d.done(); ++i) {
    d.step();
    if (std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count() >= max_ms) break;
  }
  return d.report();
}

bool Fitter::drape_done() const { return live_drape().done(); }

MatX3 Fitter::drape_positions() const { return unweld(welded_, live_drape().positions()); }

void Fitter::drape_finish() {
  Drape& d = live_drape();
  d.finish();
  keep_drape(d);
  timings_ms_["drape"] = d.report().precompute_ms + d.report().ms;
  live_drape_.reset();
  invalidate(Step::metrics);
}

void Fitter::drape_discard() {
  live_drape_.reset();
  invalidate(Step::drape);
}

}  // namespace gf
