# End-to-end tests: the real stage executables run on copies of the shared sample data made in
# scratch folders, or on logs the simulator writes (tests/e2e/*_e2e_test.cpp -> tbv_e2e_tests,
# label e2e; the unit label is left to tests that need no whole log).
file(GLOB e2e_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_e2e_test.cpp)
if(NOT e2e_sources)
  return()
endif()
add_executable(tbv_e2e_tests ${e2e_sources})
set(e2e_libs tbv_test_support GTest::gtest_main tbv_core)
foreach(lib tbv_sim tbv_ortho tbv_egoview tbv_perturb tbv_render tbv_imageio tbv_log tbv_formats tbv_map tbv_geometry)
  if(TARGET ${lib})
    list(APPEND e2e_libs ${lib})
  endif()
endforeach()
target_link_libraries(tbv_e2e_tests PRIVATE ${e2e_libs})
target_compile_definitions(tbv_e2e_tests PRIVATE TBV_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")
tbv_target_defaults(tbv_e2e_tests)
get_property(executables GLOBAL PROPERTY TBV_EXECUTABLES)  # every tbv-<name> (tbv_add_stage)
if(executables)
  add_dependencies(tbv_e2e_tests ${executables})
endif()
gtest_discover_tests(tbv_e2e_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS e2e)

# The damaged-input maker of bad_inputs_test.sh (not a test itself).
add_executable(tbv_damage_log damage_log.cpp)
target_link_libraries(tbv_damage_log PRIVATE tbv_formats tbv_imageio tbv_core)
tbv_target_defaults(tbv_damage_log)
