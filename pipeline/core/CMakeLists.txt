tbv_add_library(core
  SOURCES files.cpp hash.cpp config.cpp manifest.cpp log_id.cpp logging.cpp stage_runner.cpp progress.cpp viewpoint.cpp bad_images.cpp
          stage_outputs.cpp options.cpp option_table.cpp tool_cli.cpp
  DEPS fmt::fmt spdlog::spdlog nlohmann_json::nlohmann_json yaml-cpp CLI11::CLI11 TBB::tbb)
target_include_directories(tbv_core PUBLIC ${CMAKE_BINARY_DIR}/generated)
target_compile_definitions(tbv_core PRIVATE TBV_SOURCE_CONFIG_DIR="${PROJECT_SOURCE_DIR}/configs")
