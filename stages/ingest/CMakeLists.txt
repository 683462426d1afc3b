tbv_add_stage(ingest LIBS tbv_log)
