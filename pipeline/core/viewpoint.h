#pragma once
// Which views a corpus is made of (config key `viewpoint`, docs/method.md §4 and §6):
//   bev       the bird's-eye view: groundmesh, ortho, rasterize, perturb
//   egoview   the front-centre camera with the map drawn in its perspective: egoview
//   both      both chains (the default)
// Ingest serves both. A stage that the viewpoint does not need is skipped by `make corpus`
// (scripts/run-stage.sh asks the stage with --print-needed) and tbv-shard packs only the
// views the viewpoint names.
#include <string_view>

#include "core/config.h"

namespace tbv {

enum class Viewpoint { Bev, EgoView, Both };

/// The config's `viewpoint` (default both); throws tbv::Error naming the config on a bad value.
Viewpoint viewpoint_of(const Config& config);

std::string_view to_string(Viewpoint viewpoint);

inline bool includes_bev(Viewpoint v) {
  return v != Viewpoint::EgoView;
}
inline bool includes_egoview(Viewpoint v) {
  return v != Viewpoint::Bev;
}

}  // namespace tbv
