# The log simulator (tbv-simulate and the end-to-end fixtures). Never linked by production stages.
tbv_add_library(sim
  SOURCES ground_surface.cpp procedural_town.cpp world_texture.cpp sim_scene.cpp camera_simulator.cpp
          lidar_simulator.cpp sensor_rig.cpp trajectory.cpp log_simulator.cpp texture_cache.cpp
  DEPS tbv_map tbv_formats tbv_imageio tbv_geometry tbv_core embree TBB::tbb opencv_core opencv_imgproc)
