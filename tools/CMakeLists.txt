# SPDX-License-Identifier: BSD-3-Clause
add_library(tsm_tool STATIC tool.cpp refine_cli.cpp)
target_link_libraries(tsm_tool PUBLIC tsm CLI11::CLI11)
target_compile_definitions(tsm_tool PRIVATE TSM_VERSION="${PROJECT_VERSION}")

set(TSM_TOOLS dmp-fit dmp-rollout simulate-lwr metric-init blend metric-refine segment demo-import)
foreach(tool IN LISTS TSM_TOOLS)
  add_executable(${tool} ${tool}.cpp)
  target_link_libraries(${tool} PRIVATE tsm_tool)
endforeach()
set(TSM_TOOLS ${TSM_TOOLS} PARENT_SCOPE)

include(GNUInstallDirs)
install(TARGETS ${TSM_TOOLS} RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The overview and the file formats, written by hand: tsm(7), tsm-formats(5).
install(FILES man/tsm.7 DESTINATION ${CMAKE_INSTALL_MANDIR}/man7)
install(FILES man/tsm-formats.5 DESTINATION ${CMAKE_INSTALL_MANDIR}/man5)

# Man pages from --help and --version (Debian's help2man), when it is there.
find_program(HELP2MAN help2man)
if(HELP2MAN)
  set(TSM_MAN_PAGES)
  # The NAME line of each page: what the tool does.
  set(TSM_NAME_dmp-fit "fit one DMP per demonstration of a dataset manifest")
  set(TSM_NAME_dmp-rollout "integrate one DMP of a DMP set into a trajectory")
  set(TSM_NAME_simulate-lwr "the simulated KUKA LWR 4+: demonstrations, ground truth, execution reports")
  set(TSM_NAME_metric-init "a first task-specific metric by multidimensional scaling")
  set(TSM_NAME_blend "a new trajectory for a new query, blended from the demonstrations")
  set(TSM_NAME_metric-refine "refine a task-specific metric on the leave-one-out or a task's cost")
  set(TSM_NAME_segment "segment a task into sub-tasks by its metric pieces")
  set(TSM_NAME_demo-import "turn logger recordings into a dataset manifest")
  foreach(tool IN LISTS TSM_TOOLS)
    set(page ${CMAKE_BINARY_DIR}/man/${tool}.1)
    add_custom_command(OUTPUT ${page}
      COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/man
      COMMAND ${HELP2MAN} --no-info --no-discard-stderr --section 1 --source "tsm ${PROJECT_VERSION}"
              --name "${TSM_NAME_${tool}}" --include ${CMAKE_CURRENT_SOURCE_DIR}/man/common.h2m
              --output ${page} $<TARGET_FILE:${tool}>
      DEPENDS ${tool} ${CMAKE_CURRENT_SOURCE_DIR}/man/common.h2m
      COMMENT "man page ${tool}.1"
      VERBATIM)
    list(APPEND TSM_MAN_PAGES ${page})
  endforeach()
  add_custom_target(man ALL DEPENDS ${TSM_MAN_PAGES})
  install(FILES ${TSM_MAN_PAGES} DESTINATION ${CMAKE_INSTALL_MANDIR}/man1)
else()
  message(STATUS "help2man not found: no man pages (Debian package help2man)")
endif()
