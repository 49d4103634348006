# SPDX-License-Identifier: BSD-3-Clause
# A project outside tsm that finds the installed package's core and calls the blender:
# it needs Eigen alone (tests/install/test_install.py configures it with nlohmann-json
# and yaml-cpp out of reach).
cmake_minimum_required(VERSION 3.22)
project(tsm_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(tsm REQUIRED COMPONENTS core)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE tsm::core)
