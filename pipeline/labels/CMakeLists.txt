tbv_add_library(labels
  SOURCES change_classes.cpp annotations.cpp distances.cpp visibility.cpp frame_labels.cpp macc.cpp scoring.cpp
  DEPS tbv_map tbv_geometry tbv_core nlohmann_json::nlohmann_json)
