tbv_add_library(egoview
  SOURCES egoview_options.cpp depth_map.cpp triangle_raster.cpp ego_geometry.cpp egoview_renderer.cpp
          change_gate.cpp egoview_stage.cpp
  DEPS tbv_perturb tbv_labels tbv_render tbv_log tbv_map tbv_imageio tbv_geometry tbv_core TBB::tbb opencv_core
       opencv_imgproc)
