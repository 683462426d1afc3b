tbv_add_library(corpus
  SOURCES corpus_shards.cpp corpus_manifest.cpp
  DEPS tbv_log tbv_map tbv_formats tbv_core)

# The demo report needs OpenCV and the BEV canvas; kept apart so tbv-shard stays light.
tbv_add_library(corpus_report
  SOURCES corpus_report.cpp
  DEPS tbv_render tbv_log tbv_imageio tbv_core)

# tbv-export: the reference's training layout (re-encodes maps, so it needs the image codecs).
tbv_add_library(corpus_export
  SOURCES corpus_export.cpp
  DEPS tbv_log tbv_map tbv_imageio tbv_core)

# The per-log stage graph from the stages' declarations (tbv-stage-graph; the Makefile's rules).
tbv_add_library(corpus_stage_graph
  SOURCES stage_graph.cpp
  DEPS tbv_corpus tbv_egoview tbv_perturb tbv_render tbv_ortho tbv_log tbv_core)
