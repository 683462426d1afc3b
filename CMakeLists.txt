cmake_minimum_required(VERSION 3.25)
project(tbvgen VERSION 0.1.0 LANGUAGES C CXX
        DESCRIPTION "Regenerates the TbV HD-map change-detection corpus from AV2/TbV logs")

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TBV_SANITIZE "Build with -fsanitize=address,undefined" OFF)
option(TBV_FUZZ "Build the libFuzzer targets (needs clang)" OFF)
option(TBV_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(TBV_BUILD_BENCH "Build the Google Benchmark programs" ON)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_ARCHIVE_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)
set(CMAKE_LIBRARY_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/lib)

# Warnings are on for project code only (see tbv_target_defaults).
set(TBV_WARNINGS -Wall -Wextra -Wpedantic)
if(TBV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(TBV_FUZZ)
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(spdlog REQUIRED)
find_package(fmt REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(TBB REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs)
find_package(embree 3 REQUIRED)
find_package(draco REQUIRED)
pkg_check_modules(LZ4 REQUIRED IMPORTED_TARGET liblz4)
pkg_check_modules(ZSTD REQUIRED IMPORTED_TARGET libzstd)
pkg_check_modules(TURBOJPEG REQUIRED IMPORTED_TARGET libturbojpeg)
pkg_check_modules(LIBARCHIVE REQUIRED IMPORTED_TARGET libarchive)
pkg_check_modules(LIBDEFLATE REQUIRED IMPORTED_TARGET libdeflate)
pkg_check_modules(SPNG REQUIRED IMPORTED_TARGET spng)

# Common settings for every project target.
function(tbv_target_defaults target)
  target_compile_options(${target} PRIVATE ${TBV_WARNINGS})
  target_compile_features(${target} PUBLIC cxx_std_20)
endfunction()

# tbv_add_library(<wing> SOURCES ... DEPS ...): one static library per wing of pipeline/,
# named tbv_<wing>; includes are rooted at pipeline/ ("core/error.h").
function(tbv_add_library wing)
  cmake_parse_arguments(ARG "" "" "SOURCES;DEPS" ${ARGN})
  set(sources "")
  foreach(src IN LISTS ARG_SOURCES)
    if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${src})
      list(APPEND sources ${src})
    else()
      message(FATAL_ERROR "tbv_${wing}: source ${src} does not exist")
    endif()
  endforeach()
  add_library(tbv_${wing} STATIC ${sources})
  target_include_directories(tbv_${wing} PUBLIC ${PROJECT_SOURCE_DIR}/pipeline)
  target_link_libraries(tbv_${wing} PUBLIC ${ARG_DEPS})
  set_target_properties(tbv_${wing} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  tbv_target_defaults(tbv_${wing})
endfunction()

# tbv_add_stage(<name> LIBS ...): the executable tbv-<name> from stages/<name>/main.cpp.
function(tbv_add_stage name)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  add_executable(tbv-${name} ${PROJECT_SOURCE_DIR}/stages/${name}/main.cpp)
  target_link_libraries(tbv-${name} PRIVATE ${ARG_LIBS})
  tbv_target_defaults(tbv-${name})
  set_property(GLOBAL APPEND PROPERTY TBV_EXECUTABLES tbv-${name})  # what the e2e tests run
endfunction()

configure_file(pipeline/core/version.h.in ${CMAKE_BINARY_DIR}/generated/core/version.h @ONLY)

add_subdirectory(pipeline)
if(NOT TBV_FUZZ)
  add_subdirectory(stages)
endif()

# The shared sample data beside the checkout (tests and benchmarks read it in place;
# $TBV_SAMPLE_DATA overrides it at run time).
get_filename_component(TBV_DEFAULT_SAMPLE_DATA ${PROJECT_SOURCE_DIR}/../shared/data ABSOLUTE)

if(TBV_BUILD_TESTS AND NOT TBV_FUZZ)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(TBV_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(TBV_BUILD_BENCH AND NOT TBV_FUZZ)
  find_package(benchmark REQUIRED)
  add_subdirectory(tests/bench)
endif()
