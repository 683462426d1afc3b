tbv_add_library(render
  SOURCES bev_canvas.cpp bev_draw.cpp coverage_raster.cpp lane_mark_style.cpp stroke_geometry.cpp map_rasterizer.cpp
          raster_config.cpp stage_support.cpp rasterize_stage.cpp
  DEPS tbv_log tbv_labels tbv_map tbv_imageio tbv_geometry tbv_core opencv_core opencv_imgproc TBB::tbb)
