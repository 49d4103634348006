# SPDX-License-Identifier: BSD-3-Clause
# A controller's build against an installed tsm: cmake -S . -B build -DCMAKE_PREFIX_PATH=PREFIX
cmake_minimum_required(VERSION 3.22)
project(tsm_embed LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 20)
find_package(tsm REQUIRED)  # both components: tsm::tsm reads the files (tsm::core alone needs Eigen only)
add_executable(blend-at-1khz main.cpp)
target_link_libraries(blend-at-1khz PRIVATE tsm::tsm)
