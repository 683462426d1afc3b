tbv_add_stage(rasterize LIBS tbv_render)
