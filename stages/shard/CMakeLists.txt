tbv_add_stage(shard LIBS tbv_corpus)
