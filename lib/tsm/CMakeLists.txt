# SPDX-License-Identifier: BSD-3-Clause
add_library(tsm  # static by default, shared with BUILD_SHARED_LIBS
  io/errors.cpp
  io/text.cpp
  io/output.cpp
  io/cleanup.cpp
  io/document.cpp
  io/trajectory_csv.cpp
  io/dataset.cpp
  io/recording_import.cpp
  io/stream_input.cpp
  io/query_schedule.cpp
  dmp/finite_difference.cpp
  dmp/formulation.cpp
  dmp/dmp.cpp
  dmp/fit.cpp
  dmp/rollout.cpp
  dmp/dmp_set_io.cpp
  dmp/normalized_rollouts.cpp
  metric/metric.cpp
  metric/weights.cpp
  metric/bindings.cpp
  metric/bandwidth.cpp
  metric/mds.cpp
  blend/blender.cpp
  blend/blend.cpp
  metric/leave_one_out.cpp
  learn/parameters.cpp
  learn/costs.cpp
  learn/optimizers.cpp
  learn/refine.cpp
  segment/segment.cpp
  sim/task.cpp
  sim/paper_synthetic.cpp
  sim/task_fields.cpp
  sim/lwr.cpp
  sim/robot.cpp
  sim/reach.cpp
  sim/obstacle_reach.cpp
  sim/pour.cpp
)
target_include_directories(tsm PUBLIC $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/lib> $<INSTALL_INTERFACE:include>)
add_library(tsm::tsm ALIAS tsm)
find_path(LBFGSPP_INCLUDE_DIR LBFGS.h PATH_SUFFIXES include REQUIRED)  # Debian liblbfgspp-dev, header-only
find_package(Threads REQUIRED)
target_include_directories(tsm PRIVATE ${LBFGSPP_INCLUDE_DIR})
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
