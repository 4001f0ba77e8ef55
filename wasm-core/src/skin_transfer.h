// Skin weights for a fitted garment from the body it was fitted on, so that it animates with
// the avatar (beyond the paper, see docs/architecture.md; exported as a rigged glTF).
//
// Cloth on the skin moves as the skin under it: a garment vertex takes the weights of the body
// surface it covers (behind it along its inward normal; the closest point where nothing is
// near behind it). Cloth off the body (a skirt between the legs, a loose sleeve) would then
// follow whichever leg is closest and tear down the middle, so the weights are blended over the
// garment's surface where it leaves the body: the smoothest weights (graph Laplacian) that keep
// the covered point's weights where the cloth touches the body, less the farther it is.
#pragma once
#include "bvh.h"
#include "types.h"

namespace gf {

// Up to four joints per vertex (unused slots: joint 0 with weight 0), weights summing to 1.
struct SkinWeights {
  MatX4i joint;
  MatX4 weight;
};

struct SkinTransferOptions {
  double contact_m = 0.01;   // cloth up to this far from the body keeps its covered point's weights
  double free_m = 0.03;      // ... and from this far on only follows its neighbours (also how far
                             // behind the closest point a covered surface may lie)
};

// @param[in] garment      fitted garment (welded: seams get one set of weights)
// @param[in] body_bvh     over the body the weights belong to
// @param[in] body_weights one row per body vertex, joints >= 0, weights >= 0 (normalised here)
// \note Throws invalid_argument for a size mismatch, negative or non-finite weights, or a
//       vertex of the body without any weight.
SkinWeights transfer_skin_weights(const TriMesh& garment, const TriMesh& body,
                                  const TriangleBvh& body_bvh, const SkinWeights& body_weights,
                                  const SkinTransferOptions& options = {});

}  // namespace gf
