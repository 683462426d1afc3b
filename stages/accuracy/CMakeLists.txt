tbv_add_stage(accuracy LIBS tbv_accuracy)
