# SPDX-License-Identifier: BSD-3-Clause
find_package(Catch2 2 REQUIRED)
find_package(orocos_kdl REQUIRED)  # test-only: the kinematics cross-check
include(Catch)

# The interpreter that has jsonschema and yaml: Debian's python3 (python3-jsonschema,
# python3-yaml), not whatever python3 comes first on PATH.
set(TSM_PYTHON /usr/bin/python3 CACHE FILEPATH "Python 3 with the jsonschema and yaml modules")
set(TSM_LASA_DIR ${PROJECT_SOURCE_DIR}/../shared/data/lasa CACHE PATH "LASA handwriting demonstrations")

add_library(tsm_test_support STATIC support/alloc_counter.cpp support/temp_dir.cpp support/catch_session.cpp)

# The library in a shared module, as a ROS 2 component or a Python extension links it:
# this fails to link unless libtsm's objects are position-independent.
add_library(tsm_pic_check MODULE support/pic_check.cpp)
target_link_libraries(tsm_pic_check PRIVATE tsm)
target_include_directories(tsm_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(tsm_test_support PUBLIC tsm Catch2::Catch2)

add_executable(tsm_unit_tests
  main.cpp
  formats/test_document.cpp
  formats/test_trajectory_csv.cpp
  formats/test_dataset.cpp
  formats/test_recording_import.cpp
  base/test_text.cpp
  base/test_errors.cpp
  base/test_stats.cpp
  base/test_names.cpp
  base/test_quaternion.cpp
  dmp/test_orientation.cpp
  blend/test_stream.cpp
  formats/test_query_csv.cpp
  os/test_process.cpp
  os/test_command_cost.cpp
  dmp/test_finite_difference.cpp
  dmp/test_formulation.cpp
  dmp/test_fit.cpp
  dmp/test_rollout.cpp
  dmp/test_time_warp.cpp
  formats/test_dmp_set_io.cpp
  formats/test_metric_io.cpp
  formats/test_task_io.cpp
  formats/test_segmentation_io.cpp
  dmp/test_normalized_rollouts.cpp
  sim/test_paper_synthetic.cpp
  metric/test_metric.cpp
  metric/test_weights.cpp
  metric/test_bindings.cpp
  metric/test_orientation_bindings.cpp
  metric/test_bandwidth.cpp
  metric/test_band.cpp
  metric/test_metric_init.cpp
  blend/test_blender.cpp
  blend/test_edge_cases.cpp
  metric/test_leave_one_out.cpp
  refine/test_optimizers.cpp
  refine/test_refine.cpp
  segment/test_segment.cpp
  segment/test_boundaries.cpp
  segment/test_recordings.cpp
  segment/test_dtw.cpp
  sim/test_lwr.cpp
  sim/test_reach.cpp
  sim/test_obstacle_reach.cpp
  sim/test_pour.cpp
  sim/test_place.cpp
  sim/test_robot.cpp
)
target_link_libraries(tsm_unit_tests PRIVATE tsm_test_support ${orocos_kdl_LIBRARIES})
target_include_directories(tsm_unit_tests PRIVATE ${orocos_kdl_INCLUDE_DIRS})
target_compile_definitions(tsm_unit_tests PRIVATE TSM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
# Under the sanitizers (scripts/test's second pass) the whole-pipeline cases, tagged
# [pipeline], are left out: each runs library code the other cases run there too, and
# together they took 6 of the pass's 11 minutes.
# The allocation tests, [alloc], count nothing under AddressSanitizer
# (support/alloc_counter.hpp): there they say so and end, and ctest reports them skipped.
# [kdl-eigen]: orocos-kdl and the instrumented Eigen disagree on allocation there
# (tests/sim/test_place.cpp says how).
if(TSM_SANITIZE)
  catch_discover_tests(tsm_unit_tests TEST_SPEC "~[pipeline]~[alloc]~[kdl-eigen]")
  catch_discover_tests(tsm_unit_tests TEST_SPEC "[alloc]" PROPERTIES SKIP_REGULAR_EXPRESSION "tsm: skipped: allocations")
else()
  catch_discover_tests(tsm_unit_tests)
endif()

# Real demonstrations: skipped (exit 77) with a message when the data are absent.
add_executable(tsm_lasa_tests dmp/test_lasa.cpp)
target_link_libraries(tsm_lasa_tests PRIVATE tsm_test_support)
add_test(NAME lasa.reproduction COMMAND tsm_lasa_tests)
set_tests_properties(lasa.reproduction PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "TSM_LASA_DIR=${TSM_LASA_DIR}")

add_executable(tsm_lasa_loo_tests metric/test_lasa_loo.cpp)
target_link_libraries(tsm_lasa_loo_tests PRIVATE tsm_test_support)
add_test(NAME lasa.leave_one_out COMMAND tsm_lasa_loo_tests)
set_tests_properties(lasa.leave_one_out PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "TSM_LASA_DIR=${TSM_LASA_DIR}")

add_executable(tsm_lasa_segment_tests segment/test_lasa_segment.cpp)
target_link_libraries(tsm_lasa_segment_tests PRIVATE tsm_test_support)
add_test(NAME lasa.segment COMMAND tsm_lasa_segment_tests)
set_tests_properties(lasa.segment PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "TSM_LASA_DIR=${TSM_LASA_DIR}")

# The vMCI pick-and-place recordings with human-marked segments: the boundary proposals
# scored against them (skipped with a message when the folder is absent).
set(TSM_VMCI_DIR ${PROJECT_SOURCE_DIR}/../shared/data/vmci-pick-and-place CACHE PATH "vMCI pick-and-place recordings")
add_executable(tsm_vmci_tests segment/test_vmci.cpp)
target_link_libraries(tsm_vmci_tests PRIVATE tsm_test_support)
add_test(NAME vmci.boundaries COMMAND tsm_vmci_tests)
set_tests_properties(vmci.boundaries PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT "TSM_VMCI_DIR=${TSM_VMCI_DIR}")

# The library's layering (lib/tsm/CMakeLists.txt), checked in words beside the build's
# own enforcement.
add_test(NAME layering.includes COMMAND ${TSM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_includes.py)
set_tests_properties(layering.includes PROPERTIES ENVIRONMENT "TSM_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
# The core types free of file formats: which headers may bring in nlohmann or yaml-cpp
# (tests/layering/check_formats.py), by the compiler's own dependency list.
get_target_property(tsm_eigen_includes Eigen3::Eigen INTERFACE_INCLUDE_DIRECTORIES)
string(REPLACE ";" "\\;" tsm_eigen_includes "${tsm_eigen_includes}")
add_test(NAME layering.formats COMMAND ${TSM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/layering/check_formats.py)
set_tests_properties(layering.formats PROPERTIES ENVIRONMENT
  "TSM_SOURCE_DIR=${PROJECT_SOURCE_DIR};TSM_CXX=${CMAKE_CXX_COMPILER};TSM_INCLUDES=${tsm_eigen_includes}")

# The Python module (python/), where it is built: its pipeline against the tools' bytes,
# under pytest (Debian's python3-pytest; no cache written into the source tree).
if(TARGET tsm_python)
  add_test(NAME python.module COMMAND ${TSM_PYTHON} -m pytest -q -p no:cacheprovider -rA
           ${CMAKE_CURRENT_SOURCE_DIR}/python/test_module.py)
  set_tests_properties(python.module PROPERTIES ENVIRONMENT
    "TSM_BIN=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};TSM_SOURCE_DIR=${PROJECT_SOURCE_DIR};TSM_PYTHON_DIR=${CMAKE_BINARY_DIR}/python")
endif()

# The fuzz corpora (seeds and every input a fuzzer found) replayed through the readers.
add_executable(tsm_fuzz_replay fuzz/fuzz_readers.cpp)
target_link_libraries(tsm_fuzz_replay PRIVATE tsm)
foreach(name IN LISTS TSM_FUZZ_TARGETS)
  add_test(NAME fuzz.replay.${name} COMMAND tsm_fuzz_replay ${name} ${CMAKE_CURRENT_SOURCE_DIR}/fuzz/corpus/${name})
endforeach()

# Command-line behaviour and schemas: the built tools run on files.
foreach(suite cli/test_errors cli/test_tools cli/test_demo_import cli/test_poses cli/test_blend cli/test_refine cli/test_paper cli/test_generalize cli/test_outputs cli/test_adversarial cli/test_plot cli/test_reports
              schemas/validate golden/pipeline
              readme/test_readme)
  # The output-kind tests (FIFOs, links, devices, stale temporaries) check system calls'
  # effects, which the sanitizers add nothing to; under them they took 160 s of the pass.
  # The report tests check the text of reports and logs the unit tests' code already
  # made under the sanitizers (46 s of the pass).
  if(TSM_SANITIZE AND (suite STREQUAL "cli/test_outputs" OR suite STREQUAL "cli/test_reports"))
    continue()
  endif()
  string(REPLACE "/" "." name ${suite})
  add_test(NAME ${name} COMMAND ${TSM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/${suite}.py)
  # TSM_SANITIZED: the suites leave out, with a message, the few whole-pipeline runs
  # whose library code the unit tests already run under the sanitizers.
  if(TSM_SANITIZE)
    set(sanitized 1)
  else()
    set(sanitized 0)
  endif()
  set_tests_properties(${name} PROPERTIES ENVIRONMENT
    "TSM_BIN=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};TSM_SOURCE_DIR=${PROJECT_SOURCE_DIR};TSM_LASA_DIR=${TSM_LASA_DIR};TSM_SANITIZED=${sanitized}")
endforeach()

# The batch experiments as a Slurm job array on a one-node cluster the test starts and
# stops (skipped, exit 77, where Slurm is not installed or cannot start).
add_test(NAME slurm.array COMMAND ${TSM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/slurm/test_array.py)
if(TSM_SANITIZE)
  set(sanitized 1)
else()
  set(sanitized 0)
endif()
set_tests_properties(slurm.array PROPERTIES SKIP_RETURN_CODE 77 ENVIRONMENT
  "TSM_BIN=${CMAKE_RUNTIME_OUTPUT_DIRECTORY};TSM_SOURCE_DIR=${PROJECT_SOURCE_DIR};TSM_SANITIZED=${sanitized}")

# Installation and a consumer project built against it (not in the sanitizer build,
# whose library a plain consumer cannot link).
if(NOT TSM_SANITIZE)
  add_test(NAME install.consumer COMMAND ${TSM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/install/test_install.py)
  set_tests_properties(install.consumer PROPERTIES ENVIRONMENT
    "TSM_BUILD_DIR=${CMAKE_BINARY_DIR};TSM_SOURCE_DIR=${PROJECT_SOURCE_DIR}" TIMEOUT 600)
endif()
