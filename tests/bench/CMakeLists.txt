# Google Benchmark programs: tests/bench/<name>_bench.cpp -> bin/tbv_bench_<name>, linked with every wing.
file(GLOB bench_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_bench.cpp)
set(tbv_all_wings "")
foreach(wing core geometry formats map log render ortho perturb egoview labels sim corpus)
  if(TARGET tbv_${wing})
    list(APPEND tbv_all_wings tbv_${wing})
  endif()
endforeach()
foreach(src IN LISTS bench_sources)
  get_filename_component(name ${src} NAME_WE)
  string(REGEX REPLACE "_bench$" "" name ${name})
  add_executable(tbv_bench_${name} ${src})
  target_link_libraries(tbv_bench_${name} PRIVATE ${tbv_all_wings} benchmark::benchmark_main)
  target_compile_definitions(tbv_bench_${name} PRIVATE TBV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
                                                      TBV_DEFAULT_SAMPLE_DATA="${TBV_DEFAULT_SAMPLE_DATA}")
  target_include_directories(tbv_bench_${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/support)  # header-only helpers
  tbv_target_defaults(tbv_bench_${name})
endforeach()
# OpenCV's encoder is what these two compare the pipeline's PNG writer with.
target_link_libraries(tbv_bench_png PRIVATE PkgConfig::SPNG opencv_imgcodecs)
target_link_libraries(tbv_bench_render PRIVATE opencv_imgcodecs)

# The floors of `make bench-corpus` (scripts/bench-corpus.sh), measured on a run's own logs.
add_executable(tbv-bench-floors corpus_floors.cpp)
target_link_libraries(tbv-bench-floors PRIVATE tbv_ortho tbv_log tbv_imageio tbv_core CLI11::CLI11 embree)
tbv_target_defaults(tbv-bench-floors)
