# SPDX-License-Identifier: BSD-3-Clause
# A project outside tsm that finds the installed package and calls the blender.
cmake_minimum_required(VERSION 3.22)
project(tsm_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(tsm REQUIRED)
add_executable(consumer main.cpp)
target_link_libraries(consumer PRIVATE tsm::tsm)
