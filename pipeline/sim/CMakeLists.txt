# The log simulator (tbv-simulate and the end-to-end fixtures). Never linked by production stages.
tbv_add_library(sim
  SOURCES ground_surface.cpp procedural_town.cpp world_texture.cpp sim_scene.cpp camera_simulator.cpp
          lidar_simulator.cpp sensor_rig.cpp trajectory.cpp log_simulator.cpp texture_cache.cpp
  DEPS tbv_map tbv_formats tbv_imageio tbv_geometry tbv_core embree TBB::tbb opencv_core opencv_imgproc)

# tbv-accuracy: the orthoimages of a simulated log against its ground truth.
tbv_add_library(sim_accuracy
  SOURCES ortho_accuracy.cpp ego_accuracy.cpp
  DEPS tbv_sim tbv_render tbv_log tbv_imageio tbv_core TBB::tbb opencv_imgproc)
