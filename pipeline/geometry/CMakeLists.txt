tbv_add_library(geometry
  SOURCES se3.cpp sim2.cpp pinhole_camera.cpp pose_interpolation.cpp polyline.cpp polygon.cpp
  DEPS tbv_core Eigen3::Eigen)
