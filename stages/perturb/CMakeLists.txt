tbv_add_stage(perturb LIBS tbv_perturb)
