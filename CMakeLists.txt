# SPDX-License-Identifier: BSD-3-Clause
cmake_minimum_required(VERSION 3.22)  # Ubuntu 22.04 (ROS 2 Humble) has 3.22
project(tsm VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(TSM_TESTS "Build the unit and command-line tests" ON)
option(TSM_BENCH "Build the Google Benchmark suite (tests/bench)" OFF)
option(TSM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(TSM_FUZZ "Build the libFuzzer targets (clang only; implies the sanitizers)" OFF)
option(TSM_PYTHON_MODULE "Build the Python module (import tsm; Debian's pybind11-dev and python3-pybind11)" ON)
option(TSM_NATIVE "Optimize for this machine's processor (-march=native): for a controller's own build; the binaries may not run elsewhere" OFF)

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
# libtsm links into shared objects (ROS 2 components, ros_control plugins, Python
# modules): position-independent code unless told otherwise; -DBUILD_SHARED_LIBS=ON
# builds and installs libtsm.so, which the installed tools find beside them.
if(NOT DEFINED CMAKE_POSITION_INDEPENDENT_CODE)
  set(CMAKE_POSITION_INDEPENDENT_CODE ON)
endif()
include(GNUInstallDirs)
if(BUILD_SHARED_LIBS AND NOT DEFINED CMAKE_INSTALL_RPATH)
  set(CMAKE_INSTALL_RPATH "$ORIGIN/../${CMAKE_INSTALL_LIBDIR}")
endif()

add_compile_options(-Wall -Wextra -Wpedantic)
# Release builds stay portable (the compiler's default target, SSE2 on x86-64) unless
# TSM_NATIVE asks for this machine's instruction set (AVX2, FMA, AVX-512 where it has them).
if(TSM_NATIVE)
  add_compile_options(-march=native)
endif()
# GCC 12 reports false -Wrestrict positives inside std::string (GCC bug 105329).
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_CXX_COMPILER_VERSION VERSION_LESS 13)
  add_compile_options(-Wno-restrict)
endif()
if(TSM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "TSM_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link)
  set(TSM_SANITIZE ON)
endif()
if(TSM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # GCC 12's flow analysis on instrumented code reports -Wmaybe-uninitialized inside
  # libstdc++'s <regex> (GCC bug 105616, -O1 with ASan); the normal build keeps the warning.
  if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
    add_compile_options(-Wno-maybe-uninitialized)
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(yaml-cpp REQUIRED)

add_subdirectory(lib/tsm)
add_subdirectory(tools)
# The Python module, where pybind11 is there (a sanitized module would need the
# sanitizer runtime preloaded into the interpreter: not under TSM_SANITIZE).
if(TSM_PYTHON_MODULE AND NOT TSM_SANITIZE)
  # For Debian's interpreter (the one python3-pybind11 and numpy are for), not the
  # first python3 on the PATH.
  if(NOT PYTHON_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(PYTHON_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the interpreter the Python module is built for")
  endif()
  find_package(pybind11 CONFIG QUIET)
  if(pybind11_FOUND)
    add_subdirectory(python)
  else()
    message(STATUS "pybind11 not found: no Python module (Debian: pybind11-dev python3-pybind11)")
  endif()
endif()

# Installation: the tools, the library and its headers, the schemas, the man pages,
# the examples, and a CMake package (find_package(tsm) gives tsm::core and tsm::tsm).
include(GNUInstallDirs)
include(CMakePackageConfigHelpers)
install(FILES ${PROJECT_SOURCE_DIR}/LICENSE ${PROJECT_SOURCE_DIR}/CITATION.cff DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/tsm)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/schemas/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tsm/schemas)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/tasks/ DESTINATION ${CMAKE_INSTALL_DATADIR}/tsm/tasks)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/examples/ DESTINATION ${CMAKE_INSTALL_DATADIR}/doc/tsm/examples)
install(EXPORT tsmTargets NAMESPACE tsm:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tsm)
configure_package_config_file(${PROJECT_SOURCE_DIR}/cmake/tsmConfig.cmake.in ${CMAKE_BINARY_DIR}/tsmConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tsm)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/tsmConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/tsmConfig.cmake ${CMAKE_BINARY_DIR}/tsmConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/tsm)

# The readers under fuzzing, in the order of TSM_FUZZ_TARGET (tests/fuzz/fuzz_readers.cpp);
# the libFuzzer targets and the corpus replay tests both come from this list.
set(TSM_FUZZ_TARGETS csv json yaml manifest dmps metric task schedule stream segmentation recording)

if(TSM_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TSM_BENCH)
  add_subdirectory(tests/bench)
endif()
if(TSM_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
