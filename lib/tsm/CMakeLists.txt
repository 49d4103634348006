add_library(tsm STATIC
  io/errors.cpp
  io/text.cpp
  io/document.cpp
  io/trajectory_csv.cpp
  io/dataset.cpp
  dmp/finite_difference.cpp
  dmp/formulation.cpp
  dmp/dmp.cpp
  dmp/fit.cpp
  dmp/rollout.cpp
  dmp/dmp_set_io.cpp
  sim/task.cpp
  sim/paper_synthetic.cpp
)
target_include_directories(tsm PUBLIC ${PROJECT_SOURCE_DIR}/lib)
target_link_libraries(tsm PUBLIC Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE yaml-cpp)
