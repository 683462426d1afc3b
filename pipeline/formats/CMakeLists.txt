tbv_add_library(formats
  SOURCES feather_reader.cpp feather_writer.cpp feather_column.cpp npy.cpp
  DEPS tbv_core PkgConfig::LZ4 PkgConfig::ZSTD)

# Image and mesh files need OpenCV, libjpeg-turbo and Draco: a separate library so the log
# readers stay light.
tbv_add_library(imageio
  SOURCES image_io.cpp
  DEPS tbv_core opencv_core opencv_imgproc opencv_imgcodecs PkgConfig::TURBOJPEG)
