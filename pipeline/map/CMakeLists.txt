tbv_add_library(map
  SOURCES lane_mark.cpp vector_map.cpp ground_raster.cpp local_map.cpp change_type.cpp
  DEPS tbv_core tbv_geometry tbv_formats nlohmann_json::nlohmann_json)
