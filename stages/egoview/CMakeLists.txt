tbv_add_stage(egoview LIBS tbv_egoview)
