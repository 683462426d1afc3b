#pragma once
// tbv-groundmesh: the ground mesh of one log (ortho/ground_mesh.h) over the +-25 m city-aligned
// neighbourhoods of every ray-cast trajectory point, Draco-compressed, checked by decoding:
//   OUT/<log_id>/groundmesh/mesh.drc   the mesh (city coordinates; read it with load_ground_mesh,
//                                      which restores the canonical order)
//   OUT/<log_id>/groundmesh/mesh.json  counts, box, quantisation, measured round-trip error
// Formats: docs/stages/groundmesh.md.
#include <Eigen/Core>

#include <string>
#include <vector>

#include "core/config.h"
#include "core/options.h"
#include "core/stage_runner.h"
#include "formats/draco_mesh.h"
#include "log/ingest_shard.h"
#include "ortho/ground_mesh.h"

namespace tbv {

inline constexpr const char* kGroundMeshFile = "mesh.drc";
inline constexpr const char* kGroundMeshSidecar = "mesh.json";
inline constexpr const char* kGroundMeshSchemaName = "tbvgen.groundmesh.mesh";
inline constexpr int kGroundMeshSchemaVersion = 1;

/// The `groundmesh:` config section.
struct GroundMeshOptions {
  double cell_m = option_default<double>("groundmesh.cell_m");
  double half_extent_m =
      option_default<double>("groundmesh.frame_neighbourhood_m");  // groundmesh.frame_neighbourhood_m
  MeshEdge edge = MeshEdge::extend;
  DracoOptions draco;
  static GroundMeshOptions from_config(const Config& config);
};

/// The points whose neighbourhoods the mesh covers.
struct MeshCentres {
  std::vector<Eigen::Vector2d> points;
  /// "casts": frames and warm-up casts (each at its sweep pose and at the pose of every image
  /// matched to it, since the ortho stage casts each image from the pose at its own timestamp);
  /// "sweeps": the log has no casts (no camera images), so every sweep that has a pose.
  std::string source;
};
/// tbv::Error(log id, ...) when the shard has neither casts nor posed sweeps.
MeshCentres mesh_centres(const IngestShard& shard);

class GroundMeshStage : public Stage {
 public:
  std::string name() const override { return "groundmesh"; }
  std::string description() const override;
  std::vector<std::string> config_sections() const override { return {"groundmesh"}; }
  std::vector<std::string> upstream_stages() const override { return {"ingest"}; }
  bool needed_for(Viewpoint viewpoint) const override { return includes_bev(viewpoint); }
  StageOutcome run(const StageContext& context) override;
};

}  // namespace tbv
