# The accuracy measurements: a run's orthoimages and ego-view maps against the simulator's ground
# truth (tbv-accuracy and the tests). Apart from sim/ so the simulator holds no measurement and
# no production stage links either.
tbv_add_library(accuracy
  SOURCES ortho_accuracy.cpp ego_accuracy.cpp
  DEPS tbv_sim tbv_render tbv_log tbv_imageio tbv_core TBB::tbb opencv_imgproc)
