# SPDX-License-Identifier: BSD-3-Clause
# libtsm, one layer per folder, each of which may include only the layers below it:
#
#   core:     base -> dmp -> metric -> blend -> refine -> segment
#                     sim -> base (and refine -> sim: the task costs)
#   formats:  the readers and writers of every file format, above the whole core
#   os:       atomic outputs, cleanup on signals, the process runner and the command
#             cost, above the formats
#
# (A -> B: A includes B.) The core knows no file format, no process and no signal:
# JSON and YAML (nlohmann, yaml-cpp) are linked into formats/ alone, and a core header
# that reached them would fail layering.formats. Each layer is an object library
# compiled with an include tree that holds only its own folder and the folders it may
# include (symbolic links under build/layers/LAYER/tsm/), so an include that runs up
# the layers fails to compile: "tsm/formats/document.hpp: No such file or directory"
# in metric/. The test layering.includes (tests/layering/check_includes.py) reads the
# same order from this file and says it in words. Two libraries: libtsm_core
# (tsm::core), the core layers, which needs Eigen alone; and libtsm (tsm::tsm), the
# formats and os layers on top of it, which needs nlohmann-json and yaml-cpp too.

# Layer, then the layers it may include (directly or through another).
set(TSM_LAYERS base dmp metric blend sim refine segment formats os)
set(TSM_LAYER_base "")
set(TSM_LAYER_dmp base)
set(TSM_LAYER_metric base dmp)
set(TSM_LAYER_blend base dmp metric)
set(TSM_LAYER_sim base)
set(TSM_LAYER_refine base dmp metric blend sim)
set(TSM_LAYER_segment base dmp metric blend sim refine)
set(TSM_LAYER_formats base dmp metric blend sim refine segment)
set(TSM_LAYER_os base dmp metric blend sim refine segment formats)
# The layers JSON and YAML are linked into.
set(TSM_FORMAT_LAYERS formats os)

set(TSM_SOURCES_base base/errors.cpp base/text.cpp base/quaternion.cpp base/orientation.cpp)
set(TSM_SOURCES_dmp
  dmp/finite_difference.cpp dmp/formulation.cpp dmp/dmp.cpp dmp/fit.cpp dmp/rollout.cpp dmp/normalized_rollouts.cpp dmp/time_warp.cpp)
set(TSM_SOURCES_metric
  metric/metric.cpp metric/provenance.cpp metric/kernels.cpp metric/regression_system.cpp metric/local_linear.cpp metric/local_quadratic.cpp metric/weights.cpp metric/bindings.cpp metric/bandwidth.cpp
  metric/leave_one_out.cpp metric/metric_init.cpp metric/support.cpp metric/band.cpp)
set(TSM_SOURCES_blend blend/blender.cpp blend/blend.cpp blend/stream.cpp)
set(TSM_SOURCES_sim
  sim/task.cpp sim/paper_synthetic.cpp sim/lwr.cpp sim/robot.cpp sim/reach.cpp sim/obstacle_reach.cpp sim/pour.cpp
  sim/place.cpp
  sim/report.cpp)
set(TSM_SOURCES_refine refine/parameters.cpp refine/costs.cpp refine/optimizers.cpp refine/refine.cpp)
set(TSM_SOURCES_segment segment/segment.cpp segment/boundaries.cpp segment/recordings.cpp segment/dtw.cpp)
set(TSM_SOURCES_formats
  formats/text_file.cpp formats/document.cpp formats/trajectory_csv.cpp formats/dataset.cpp formats/recording_import.cpp
  formats/query_csv.cpp formats/dmp_set_io.cpp formats/metric_io.cpp formats/report_io.cpp formats/task_fields.cpp formats/logs.cpp
  formats/task_io.cpp formats/segmentation_io.cpp)
set(TSM_SOURCES_os os/output.cpp os/cleanup.cpp os/process.cpp os/command_cost.cpp)

find_path(LBFGSPP_INCLUDE_DIR LBFGS.h PATH_SUFFIXES include REQUIRED)  # Debian liblbfgspp-dev, header-only
find_package(Threads REQUIRED)
set(TSM_CORE_LAYERS base dmp metric blend sim refine segment)
set(tsm_core_objects "")
set(tsm_format_objects "")
foreach(layer IN LISTS TSM_LAYERS)
  set(tree ${CMAKE_BINARY_DIR}/layers/${layer})
  file(REMOVE_RECURSE ${tree})
  file(MAKE_DIRECTORY ${tree}/tsm)
  foreach(visible IN LISTS TSM_LAYER_${layer} ITEMS ${layer})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${visible} ${tree}/tsm/${visible} SYMBOLIC)
  endforeach()
  add_library(tsm_${layer} OBJECT ${TSM_SOURCES_${layer}})
  target_include_directories(tsm_${layer} PRIVATE ${tree})
  target_link_libraries(tsm_${layer} PRIVATE Eigen3::Eigen)
  if(layer IN_LIST TSM_FORMAT_LAYERS)
    target_link_libraries(tsm_${layer} PRIVATE nlohmann_json::nlohmann_json yaml-cpp)
  endif()
  if(layer IN_LIST TSM_CORE_LAYERS)
    list(APPEND tsm_core_objects $<TARGET_OBJECTS:tsm_${layer}>)
  else()
    list(APPEND tsm_format_objects $<TARGET_OBJECTS:tsm_${layer}>)
  endif()
endforeach()
target_include_directories(tsm_refine PRIVATE ${LBFGSPP_INCLUDE_DIR})

# Static by default, shared with BUILD_SHARED_LIBS.
add_library(tsm_core ${tsm_core_objects})
set_target_properties(tsm_core PROPERTIES EXPORT_NAME core)
target_include_directories(tsm_core PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/lib> $<INSTALL_INTERFACE:include>)
target_link_libraries(tsm_core PUBLIC Eigen3::Eigen Threads::Threads)
add_library(tsm::core ALIAS tsm_core)
add_library(tsm ${tsm_format_objects})
add_library(tsm::tsm ALIAS tsm)
target_link_libraries(tsm PUBLIC tsm_core nlohmann_json::nlohmann_json PRIVATE yaml-cpp)

include(GNUInstallDirs)
# Where load_task finds a task by name (formats/task_io.hpp: task_file).
set_property(SOURCE formats/task_io.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  "TSM_TASKS_INSTALL_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/tsm/tasks\""
  "TSM_TASKS_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}/data/tasks\"")
install(TARGETS tsm_core tsm EXPORT tsmTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tsm
        FILES_MATCHING PATTERN "*.hpp")
