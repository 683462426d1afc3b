tbv_add_stage(simulate LIBS tbv_sim)
