# SPDX-License-Identifier: BSD-3-Clause
# libtsm, one layer per folder, each of which may include only the layers below it:
#
#   base -> io -> dmp -> metric -> blend -> refine -> segment
#                 sim -> io (and refine -> sim: the task costs)
#
# (A -> B: A includes B.) Each layer is an object library compiled with an include
# tree that holds only its own folder and the folders it may include (symbolic links
# under build/layers/LAYER/tsm/), so an include that runs up the layers fails to
# compile: "tsm/refine/costs.hpp: No such file or directory" in metric/. The test
# layering.includes (tests/layering/check_includes.py) reads the same order from this
# file and says it in words. libtsm (tsm::tsm) is all of them in one library.

# Layer, then the layers it may include (directly or through another).
set(TSM_LAYERS base io dmp metric blend sim refine segment)
set(TSM_LAYER_base "")
set(TSM_LAYER_io base)
set(TSM_LAYER_dmp base io)
set(TSM_LAYER_metric base io dmp)
set(TSM_LAYER_blend base io dmp metric)
set(TSM_LAYER_sim base io)
set(TSM_LAYER_refine base io dmp metric blend sim)
set(TSM_LAYER_segment base io dmp metric blend sim refine)

set(TSM_SOURCES_base base/errors.cpp)
set(TSM_SOURCES_io
  io/text.cpp io/output.cpp io/cleanup.cpp io/document.cpp io/trajectory_csv.cpp io/dataset.cpp
  io/recording_import.cpp io/query_csv.cpp io/process.cpp)
set(TSM_SOURCES_dmp
  dmp/finite_difference.cpp dmp/formulation.cpp dmp/dmp.cpp dmp/fit.cpp dmp/rollout.cpp dmp/dmp_set_io.cpp
  dmp/normalized_rollouts.cpp)
set(TSM_SOURCES_metric
  metric/metric.cpp metric/metric_io.cpp metric/weights.cpp metric/bindings.cpp metric/bandwidth.cpp metric/leave_one_out.cpp
  metric/metric_init.cpp)
set(TSM_SOURCES_blend blend/blender.cpp blend/blend.cpp blend/stream.cpp)
set(TSM_SOURCES_sim
  sim/task.cpp sim/paper_synthetic.cpp sim/task_fields.cpp sim/lwr.cpp sim/robot.cpp sim/reach.cpp
  sim/obstacle_reach.cpp sim/pour.cpp sim/report.cpp
  sim/report_io.cpp)
set(TSM_SOURCES_refine refine/parameters.cpp refine/costs.cpp refine/optimizers.cpp refine/refine.cpp)
set(TSM_SOURCES_segment segment/segment.cpp segment/boundaries.cpp)

find_path(LBFGSPP_INCLUDE_DIR LBFGS.h PATH_SUFFIXES include REQUIRED)  # Debian liblbfgspp-dev, header-only
find_package(Threads REQUIRED)
set(tsm_layer_objects "")
foreach(layer IN LISTS TSM_LAYERS)
  set(tree ${CMAKE_BINARY_DIR}/layers/${layer})
  file(REMOVE_RECURSE ${tree})
  file(MAKE_DIRECTORY ${tree}/tsm)
  foreach(visible IN LISTS TSM_LAYER_${layer} ITEMS ${layer})
    file(CREATE_LINK ${CMAKE_CURRENT_SOURCE_DIR}/${visible} ${tree}/tsm/${visible} SYMBOLIC)
  endforeach()
  add_library(tsm_${layer} OBJECT ${TSM_SOURCES_${layer}})
  target_include_directories(tsm_${layer} PRIVATE ${tree})
  target_link_libraries(tsm_${layer} PRIVATE Eigen3::Eigen nlohmann_json::nlohmann_json)
  list(APPEND tsm_layer_objects $<TARGET_OBJECTS:tsm_${layer}>)
endforeach()
target_link_libraries(tsm_io PRIVATE yaml-cpp)
target_include_directories(tsm_refine PRIVATE ${LBFGSPP_INCLUDE_DIR})

add_library(tsm ${tsm_layer_objects})  # static by default, shared with BUILD_SHARED_LIBS
target_include_directories(tsm PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/lib> $<INSTALL_INTERFACE:include>)
add_library(tsm::tsm ALIAS tsm)
target_link_libraries(tsm PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json Threads::Threads PRIVATE yaml-cpp)

include(GNUInstallDirs)
# Where load_task finds a task by name (sim/task.hpp: task_file).
set_property(SOURCE sim/task.cpp APPEND PROPERTY COMPILE_DEFINITIONS
  "TSM_TASKS_INSTALL_DIR=\"${CMAKE_INSTALL_FULL_DATADIR}/tsm/tasks\""
  "TSM_TASKS_SOURCE_DIR=\"${PROJECT_SOURCE_DIR}/data/tasks\"")
install(TARGETS tsm EXPORT tsmTargets ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}
        RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/tsm
        FILES_MATCHING PATTERN "*.hpp")
