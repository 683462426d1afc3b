tbv_add_stage(accuracy LIBS tbv_sim_accuracy)
