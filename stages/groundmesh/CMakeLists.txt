tbv_add_stage(groundmesh LIBS tbv_ortho)
