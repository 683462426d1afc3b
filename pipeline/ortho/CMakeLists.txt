tbv_add_library(ortho
  SOURCES ground_mesh.cpp groundmesh_stage.cpp
          embree_scene.cpp ego_mask.cpp hole_fill.cpp ortho_renderer.cpp inverse_projection.cpp ortho_stage.cpp
  DEPS tbv_log tbv_map tbv_formats_mesh tbv_render tbv_imageio tbv_core embree TBB::tbb)
