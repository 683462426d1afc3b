tbv_add_library(corpus
  SOURCES corpus_shards.cpp
  DEPS tbv_log tbv_map tbv_formats tbv_core)
