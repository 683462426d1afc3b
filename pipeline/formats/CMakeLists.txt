tbv_add_library(formats
  SOURCES feather_reader.cpp feather_writer.cpp feather_column.cpp npy.cpp tar_writer.cpp
  DEPS tbv_core PkgConfig::LZ4 PkgConfig::ZSTD)

# Image and mesh files need OpenCV, libjpeg-turbo, libdeflate, libspng and Draco: a separate library so
# the log readers stay light.
tbv_add_library(imageio
  SOURCES image_io.cpp camera_image.cpp png_writer.cpp deflate_segments.cpp
  DEPS tbv_core opencv_core opencv_imgproc PkgConfig::TURBOJPEG PkgConfig::LIBDEFLATE PkgConfig::SPNG)

# Draco (.drc) triangle-mesh files: separate so that only the ground-mesh users link Draco.
tbv_add_library(formats_mesh SOURCES draco_mesh.cpp DEPS tbv_core tbv_geometry draco::draco Eigen3::Eigen)
