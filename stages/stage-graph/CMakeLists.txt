tbv_add_stage(stage-graph LIBS tbv_corpus_stage_graph)
# The Makefile's per-log rules, regenerated whenever a stage's declarations may have changed.
add_custom_command(OUTPUT ${CMAKE_BINARY_DIR}/stage_graph.mk
  COMMAND tbv-stage-graph --make > ${CMAKE_BINARY_DIR}/stage_graph.mk.tmp
  COMMAND ${CMAKE_COMMAND} -E rename ${CMAKE_BINARY_DIR}/stage_graph.mk.tmp ${CMAKE_BINARY_DIR}/stage_graph.mk
  DEPENDS tbv-stage-graph
  COMMENT "Writing the stage graph for the Makefile")
add_custom_target(stage_graph_mk ALL DEPENDS ${CMAKE_BINARY_DIR}/stage_graph.mk)
