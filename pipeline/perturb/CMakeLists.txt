tbv_add_library(perturb
  SOURCES rng.cpp perturb_options.cpp mark_substitution.cpp perturb_json.cpp lane_changes.cpp
          crosswalk_changes.cpp change_table.cpp frame_perturber.cpp perturb_stage.cpp
  DEPS tbv_render tbv_log tbv_map tbv_geometry tbv_core)
