# One executable per stage: stages/<name>/main.cpp -> bin/tbv-<name>.
# Each folder's CMakeLists.txt calls tbv_add_stage(<name> LIBS ...).
file(GLOB stage_dirs LIST_DIRECTORIES true ${CMAKE_CURRENT_SOURCE_DIR}/*)
foreach(dir IN LISTS stage_dirs)
  if(IS_DIRECTORY ${dir} AND EXISTS ${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()
