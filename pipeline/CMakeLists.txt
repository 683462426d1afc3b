# The wings of libtbv, bottom-up: each only links the ones listed before it.
foreach(wing core geometry formats map log render ortho perturb egoview labels changefreq corpus sim accuracy)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${wing}/CMakeLists.txt)
    add_subdirectory(${wing})
  endif()
endforeach()
