// Native timings of each stage, on the same procedural cases as bench.ts (a torso of 7k-26k
// vertices bent forward by its skeleton, a flared tube garment of 2.0k-4.4k vertices).
// Run by npm run bench after the native build; prints a markdown table, median of 5 runs.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include "fit.h"

namespace {

// A tube along +Y with `rings` rings of `segments` vertices, radius r(y, angle); caps optional.
gf::TriMesh tube(int rings, int segments, double y0, double y1, bool capped,
                 double (*radius)(double, double)) {
  gf::TriMesh m;
  const int n = rings * segments + (capped ? 2 : 0);
  m.V.resize(n, 3);
  for (int i = 0; i < rings; ++i)
    for (int k = 0; k < segments; ++k) {
      const double y = y0 + (y1 - y0) * i / (rings - 1), a = 2 * M_PI * k / segments;
      const double r = radius(y, a);
      m.V.row(i * segments + k) << r * std::cos(a), y, -r * std::sin(a);
    }
  std::vector<Eigen::Vector3i> f;
  for (int i = 0; i + 1 < rings; ++i)
    for (int k = 0; k < segments; ++k) {
      const int a = i * segments + k, b = i * segments + (k + 1) % segments;
      f.emplace_back(a, b, a + segments);
      f.emplace_back(b, b + segments, a + segments);
    }
  if (capped) {
    const int bottom = rings * segments, top = bottom + 1, last = (rings - 1) * segments;
    m.V.row(bottom) << 0, y0, 0;
    m.V.row(top) << 0, y1, 0;
    for (int k = 0; k < segments; ++k) {
      const int k1 = (k + 1) % segments;
      f.emplace_back(bottom, k1, k);
      f.emplace_back(top, last + k, last + k1);
    }
  }
  m.F.resize(f.size(), 3);
  for (size_t i = 0; i < f.size(); ++i) m.F.row(i) = f[i].transpose();
  return m;
}

gf::Skeleton spine(double bend) {
  gf::Skeleton s;
  s.parent = {-1, 0};
  s.names = {"spine01", "spine02"};
  s.head.resize(2, 3);
  s.tail.resize(2, 3);
  s.head << 0, 0.05, 0, 0, 0.6, 0;
  s.tail << 0, 0.6, 0, 0, 0.6 + 0.55 * std::cos(bend), 0.55 * std::sin(bend);
  return s;
}

double median(std::vector<double> v) {
  std::sort(v.begin(), v.end());
  return v[v.size() / 2];
}

}  // namespace

int main() {
  // BENCH_ONLY=drape: the drape alone.
  const char* only = std::getenv("BENCH_ONLY");
  const bool drape_only = only && std::string(only) == "drape";
  const int cases[3][2] = {{2000, 7000}, {3000, 13000}, {4400, 26000}};
  const char* keys[] = {"tet_volume", "align_precompute", "align_solve", "regions",
                        "adjust_precompute", "adjust", "metrics", "total"};
  std::printf("native, median of 5 runs (ms)\n\n| case |");
  for (const char* k : keys) std::printf(" %s |", k);
  std::printf("\n|---|");
  for (size_t i = 0; i < std::size(keys); ++i) std::printf("---|");
  std::printf("\n");
  for (const auto& c : cases) {
    if (drape_only) break;
    const int segB = int(std::round(std::sqrt(c[1] / 2.0))), ringsB = c[1] / segB;
    const int segG = int(std::round(std::sqrt(c[0] / 1.2))), ringsG = c[0] / segG;
    std::map<std::string, std::vector<double>> t;
    for (int run = 0; run < 5; ++run) {
      gf::Fitter f;
      f.set_body(tube(ringsB, segB, 0, 1.2, true,
                      [](double y, double) { return 0.15 + 0.02 * std::sin(y * 30); }));
      f.set_body_skeleton(spine(0));
      f.set_garment(tube(ringsG, segG, 0.2, 1.0, false, [](double y, double a) {
        return 0.17 + 0.01 * std::sin(6 * a) * std::max(0.0, 0.5 - y);
      }));
      const gf::Skeleton g = spine(0.05);
      f.set_garment_skeleton(g.head, g.tail);
      f.run(gf::Stage::metrics);
      const std::string report = f.report_json();
      for (const char* k : keys) {
        const auto at = report.find(std::string("\"") + k + "\":");
        t[k].push_back(at == std::string::npos ? 0.0 : std::atof(report.c_str() + at + std::strlen(k) + 3));
      }
    }
    std::printf("| G%.1fk / H%dk |", c[0] / 1000.0, c[1] / 1000);
    for (const char* k : keys) std::printf(" %.1f |", median(t[k]));
    std::printf("\n");
  }

  // The drape after the fit (drape.h) of the largest case, once: steps to rest and time.
  {
    gf::Fitter f;
    const gf::TriMesh body = tube(26000 / 114, 114, 0, 1.2, true, [](double y, double) { return 0.15 + 0.02 * std::sin(y * 30); });
    f.set_body(body);
    f.set_body_skeleton(spine(0));
    f.set_garment(tube(4400 / 61, 61, 0.2, 1.0, false, [](double y, double a) {
      return 0.17 + 0.01 * std::sin(6 * a) * std::max(0.0, 0.5 - y);
    }));
    const gf::Skeleton g = spine(0.05);
    f.set_garment_skeleton(g.head, g.tail);
    // Loading regions: the body's band under the top of the garment carries it (the procedural
    // skeleton has no landmarks for default regions).
    gf::VecX t = gf::VecX::Zero(body.V.rows());
    for (int i = 0; i < t.size(); ++i) t[i] = std::clamp(1.0 - std::abs(body.V(i, 1) - 0.95) / 0.06, 0.0, 1.0);
    f.set_regions(t);
    f.set_option("drape", 1);
    f.run(gf::Stage::metrics);
    const std::string report = f.report_json();
    const auto at = report.find("\"drape\":");
    std::printf("\ndrape of G4.4k / H26k: %s\n", at == std::string::npos ? "(none)" : report.substr(at, report.find("\"metrics_before\"", at) - at).c_str());
  }
}
