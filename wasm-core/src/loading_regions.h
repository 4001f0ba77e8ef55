// Loading regions (paper §5.1): a coefficient t in [0,1] per body vertex, 1 at a region's
// centre, 0 on its border and outside. Defaults for any rigged body come from its skeleton.
#pragma once
#include "types.h"

namespace gf {

struct LoadingRegion {
  std::string name;        // "shoulders", "upper_back", "waist", "hips"
  VecX t;                  // per body vertex
  std::vector<int> vertices;   // body vertices of the region, border (t = 0) included
};

// Default regions computed from the skeleton (joint names where recognisable, MakeHuman,
// Mixamo and similar, else the skeleton's geometry): shoulders and upper back around the
// shoulder joints, a waist band, the hips. Smooth from 1 at a centre to 0 at the border.
std::vector<LoadingRegion> default_loading_regions(const TriMesh& body, const Skeleton& skeleton);

// Per-vertex maximum over regions.
VecX combine_regions(const std::vector<LoadingRegion>& regions, int body_vertex_count);

}  // namespace gf
