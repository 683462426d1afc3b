tbv_add_stage(ortho LIBS tbv_ortho)
