tbv_add_library(ortho
  SOURCES ground_mesh.cpp groundmesh_stage.cpp
          embree_scene.cpp ego_mask.cpp hole_fill.cpp mesh_view.cpp ortho_renderer.cpp inverse_projection.cpp ortho_stage.cpp
  DEPS tbv_log tbv_map tbv_formats_mesh tbv_render tbv_imageio tbv_core embree TBB::tbb)
# mesh_view.cpp relies on every evaluation of one expression giving the same bits (watertight
# shared edges): no fused multiply-add where a -march allows it.
set_source_files_properties(mesh_view.cpp PROPERTIES COMPILE_OPTIONS -ffp-contract=off)
