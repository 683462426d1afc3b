# One GoogleTest executable per wing: tests/unit/<wing>/*_test.cpp -> tbv_<wing>_tests.
# Tests find the shared sample data through TBV_SAMPLE_DATA (default: ../shared/data beside
# the project root) and skip with a message when it is absent.
add_library(tbv_test_support STATIC support/test_support.cpp)
target_include_directories(tbv_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/support)
target_link_libraries(tbv_test_support PUBLIC tbv_core GTest::gtest)
target_compile_definitions(tbv_test_support PRIVATE
  TBV_DEFAULT_SAMPLE_DATA="${TBV_DEFAULT_SAMPLE_DATA}"
  TBV_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
  TBV_BINARY_DIR="${CMAKE_BINARY_DIR}")
tbv_target_defaults(tbv_test_support)

function(tbv_add_unit_tests wing)
  cmake_parse_arguments(ARG "" "" "LIBS" ${ARGN})
  file(GLOB sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/unit/${wing}/*_test.cpp)
  if(NOT sources)
    return()
  endif()
  add_executable(tbv_${wing}_tests ${sources})
  target_link_libraries(tbv_${wing}_tests PRIVATE ${ARG_LIBS} tbv_test_support GTest::gtest_main GTest::gmock)
  tbv_target_defaults(tbv_${wing}_tests)
  gtest_discover_tests(tbv_${wing}_tests DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

tbv_add_unit_tests(core LIBS tbv_core)
if(TARGET tbv_geometry)
  tbv_add_unit_tests(geometry LIBS tbv_geometry)
endif()
if(TARGET tbv_formats)
  tbv_add_unit_tests(formats LIBS tbv_formats)
endif()
if(TARGET tbv_map)
  tbv_add_unit_tests(map LIBS tbv_map)
endif()
if(TARGET tbv_log)
  tbv_add_unit_tests(log LIBS tbv_log)
endif()
if(TARGET tbv_render)
  tbv_add_unit_tests(render LIBS tbv_render opencv_imgcodecs)  # imgcodecs: the PNG tests read back with OpenCV too
endif()
if(TARGET tbv_perturb)
  tbv_add_unit_tests(perturb LIBS tbv_perturb tbv_sim)  # tbv_sim: the procedural town's map
endif()
if(TARGET tbv_egoview)
  tbv_add_unit_tests(egoview LIBS tbv_egoview)
endif()
if(TARGET tbv_labels)
  tbv_add_unit_tests(labels LIBS tbv_labels)
  if(TARGET tbv-score)
    add_dependencies(tbv_labels_tests tbv-score)  # the scorer's end-to-end tests run the binary
  endif()
endif()
if(TARGET tbv_changefreq)
  tbv_add_unit_tests(changefreq LIBS tbv_changefreq)
endif()
if(TARGET tbv_accuracy)
  tbv_add_unit_tests(accuracy LIBS tbv_accuracy)
endif()
if(TARGET tbv_sim)
  tbv_add_unit_tests(sim LIBS tbv_sim)
endif()
if(TARGET tbv_corpus AND TARGET tbv_corpus_export)
  tbv_add_unit_tests(corpus LIBS tbv_corpus tbv_corpus_export tbv_corpus_stage_graph)
  if(TARGET stage_graph_mk)
    add_dependencies(tbv_corpus_tests stage_graph_mk)  # StageGraph reads the generated fragment
  endif()
endif()
if(TARGET tbv_ortho)
  tbv_add_unit_tests(ortho LIBS tbv_ortho)
endif()

# Fuzz seed corpora are replayed as regression tests (every file, through the same entry point).
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/CMakeLists.txt)
  include(${CMAKE_CURRENT_SOURCE_DIR}/fuzz/replay.cmake OPTIONAL)
endif()

# The shared sample data: present, or skipped with a message -- a failure when CI is set
# (tests/support/check_sample_data.sh), so a CI runner without it does not pass by skipping.
add_test(NAME sample_data_present
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/support/check_sample_data.sh ${TBV_DEFAULT_SAMPLE_DATA})
set_tests_properties(sample_data_present PROPERTIES LABELS unit SKIP_RETURN_CODE 77)
add_test(NAME sample_data_ci_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/sample_data_ci_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(sample_data_ci_test PROPERTIES LABELS unit TIMEOUT 120)

# End-to-end tests run the real executables (stages/) on shared and simulated data.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/e2e/CMakeLists.txt)
  add_subdirectory(e2e)
endif()

# A real single-node Slurm (tests/slurm/start-local-slurm.sh) running scripts/slurm/* end to end;
# skips (77) when Slurm cannot be installed (not root).
add_test(NAME slurm_array_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_array_test.sh)
set_tests_properties(slurm_array_test PROPERTIES LABELS slurm TIMEOUT 180 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)

# The demo corpus through a real Slurm job array must equal the `make corpus` result byte for byte.
add_test(NAME slurm_corpus_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm/slurm_corpus_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(slurm_corpus_test PROPERTIES LABELS slurm TIMEOUT 1200 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)

# Corpus regeneration through the Makefile: resume after kill -9, -j1 = -j2, staleness, bad logs.
add_test(NAME corpus_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/corpus_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(corpus_test PROPERTIES LABELS e2e TIMEOUT 2400 RUN_SERIAL TRUE)

# Kill anywhere, short form: make corpus killed -9 (its process group) inside ortho, the shard
# step and the manifest merge, re-run after each, ends byte-identical; `make soak` runs 24 kills.
add_test(NAME kill_anywhere_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/kill_anywhere_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(kill_anywhere_test PROPERTIES LABELS e2e TIMEOUT 1200 RUN_SERIAL TRUE ENVIRONMENT "KILLS=3;SIM_SECONDS=2")

# Concurrent runs on one OUT: a per-(log, stage) lock across hosts, stale-lock recovery.
add_test(NAME concurrency_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/concurrency_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(concurrency_test PROPERTIES LABELS e2e TIMEOUT 900 RUN_SERIAL TRUE)

# A full disk and a read-only OUT on a small tmpfs (needs root to mount: skips otherwise).
add_test(NAME full_disk_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/full_disk_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(full_disk_test PROPERTIES LABELS e2e TIMEOUT 900 RUN_SERIAL TRUE SKIP_RETURN_CODE 77)

# The bad-input catalogue: every damaged log beside a good one through `make corpus`.
add_test(NAME bad_inputs_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/bad_inputs_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(bad_inputs_test PROPERTIES LABELS e2e TIMEOUT 1800 RUN_SERIAL TRUE)

# Orthoimage accuracy against simulated ground truth (offset, coverage, PSNR floors).
add_test(NAME accuracy_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/accuracy_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(accuracy_test PROPERTIES LABELS e2e TIMEOUT 2400 RUN_SERIAL TRUE)

# Training on the corpus (docs/training.md): the Python package python/tbvgen over a corpus of two
# simulated logs (a train log and an annotated val log, scripts/sim-train-corpus.sh), made once by
# the fixture test and shared by the dataset, training and tbv-changefreq tests. Debian's
# python3-torch lives in /usr/bin/python3's dist-packages, so that interpreter comes first.
find_program(TBV_PYTHON3 NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
find_program(TBV_PYTHON3 NAMES python3)
set(train_corpus_dir ${CMAKE_BINARY_DIR}/test-scratch/train_corpus)
add_test(NAME train_corpus_fixture
         COMMAND ${CMAKE_COMMAND} -E env BUILD=${CMAKE_BINARY_DIR}
                 bash ${PROJECT_SOURCE_DIR}/scripts/sim-train-corpus.sh ${train_corpus_dir})
set_tests_properties(train_corpus_fixture PROPERTIES LABELS e2e TIMEOUT 900 FIXTURES_SETUP train_corpus)
add_test(NAME python_dataset_test
         COMMAND ${TBV_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/python/dataset_test.py ${train_corpus_dir}/corpus)
add_test(NAME python_train_test
         COMMAND ${TBV_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/python/train_test.py ${train_corpus_dir}/corpus
                 ${CMAKE_BINARY_DIR} ${train_corpus_dir})
set_tests_properties(python_dataset_test python_train_test PROPERTIES
                     LABELS e2e TIMEOUT 600 FIXTURES_REQUIRED train_corpus SKIP_RETURN_CODE 77)
add_test(NAME python_layout_v3_test
         COMMAND ${TBV_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/python/layout_v3_test.py
                 ${CMAKE_BINARY_DIR}/test-scratch/layout_v3)
set_tests_properties(python_layout_v3_test PROPERTIES LABELS unit TIMEOUT 120 SKIP_RETURN_CODE 77)
if(TARGET tbv-changefreq)
  add_executable(tbv_changefreq_sim_test e2e/changefreq_sim_test.cpp)
  target_link_libraries(tbv_changefreq_sim_test PRIVATE tbv_changefreq tbv_test_support GTest::gtest_main)
  tbv_target_defaults(tbv_changefreq_sim_test)
  add_dependencies(tbv_changefreq_sim_test tbv-changefreq)
  add_test(NAME changefreq_sim_test COMMAND tbv_changefreq_sim_test)
  set_tests_properties(changefreq_sim_test PROPERTIES LABELS e2e TIMEOUT 120 FIXTURES_REQUIRED train_corpus
                       ENVIRONMENT "TBV_TRAIN_CORPUS_DIR=${train_corpus_dir}")
endif()

# Official splits and frames through make corpus, and tbv-export checked by an independent
# re-implementation of the reference's globbing and name parsing (tests/e2e/reference_layout_check.py).
add_test(NAME export_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/export_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(export_test PROPERTIES LABELS e2e TIMEOUT 2400 RUN_SERIAL TRUE)

# One command line for every executable, unknown config keys refused (core/tool_cli.h, core/options.h).
add_test(NAME cli_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/cli_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(cli_test PROPERTIES LABELS e2e TIMEOUT 600)

# ortho.output_format: png through make corpus, tbv-report and tbv-accuracy.
add_test(NAME png_output_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/png_output_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(png_output_test PROPERTIES LABELS e2e TIMEOUT 1200 RUN_SERIAL TRUE)

# configs/reference.yaml: every reference-parity switch takes effect (docs/parity.md).
add_test(NAME reference_config_test COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/e2e/reference_config_test.sh ${CMAKE_BINARY_DIR})
set_tests_properties(reference_config_test PROPERTIES LABELS e2e TIMEOUT 1200 RUN_SERIAL TRUE)

# The documentation pictures no stage writes (scripts/make-doc-images.sh; `make doc-images`).
add_executable(tbv_doc_picture tools/doc_picture.cpp)
target_link_libraries(tbv_doc_picture PRIVATE tbv_render tbv_log tbv_map tbv_imageio tbv_core CLI11::CLI11)
tbv_target_defaults(tbv_doc_picture)
