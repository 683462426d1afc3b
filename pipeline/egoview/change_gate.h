#pragma once
// The ego-view gate of a synthetic change (docs/method.md §7.6, improved per §11 item 19): the
// changed geometry is densified to egoview.gate_spacing_m, lifted onto the ground, and the
// change is visible when at least one sample projects validly into the image (z > 0, inside)
// and, with egoview.gate_occlusion, also passes the LiDAR depth test. The reference tests only
// the raw changed vertices and no occlusion.
#include <nlohmann/json.hpp>

#include <vector>

#include "egoview/egoview_options.h"
#include "egoview/egoview_renderer.h"
#include "geometry/polyline.h"
#include "perturb/perturbations.h"

namespace tbv {

struct GateResult {
  int samples = 0;     // densified points tested
  int in_image = 0;    // valid projections
  int unoccluded = 0;  // valid and passing the depth test
  bool visible = false;
  nlohmann::json to_json() const;
};

/// The changed geometry of a perturbation, city frame: edited boundary sides (from `base`),
/// the bike lanes' new lines, the deleted or inserted crosswalk's closed ring.
std::vector<Polyline3> changed_geometry(const Perturbation& p, const LocalMap& base);

/// The visibility test of polylines (densified in 2-D, heights from the scene's ground).
GateResult sample_visibility(const std::vector<Polyline3>& city_polylines, const EgoViewScene& scene,
                             const EgoViewOptions& options);

}  // namespace tbv
