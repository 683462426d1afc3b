tbv_add_stage(score LIBS tbv_labels CLI11::CLI11)
