// SPDX-License-Identifier: BSD-3-Clause
// Linked into a shared module (tests/CMakeLists.txt: tsm_pic_check), as a ROS 2
// component, a ros_control plugin or a Python extension links libtsm: the link fails
// with "relocation ... can not be used when making a shared object" unless the
// library's objects are position-independent. It calls into every layer so that the
// linker pulls their objects from the static archive.
#include "tsm/formats/task_io.hpp"
#include "tsm/blend/blender.hpp"
#include "tsm/formats/dmp_set_io.hpp"
#include "tsm/refine/costs.hpp"
#include "tsm/refine/refine.hpp"
#include "tsm/metric/metric_init.hpp"
#include "tsm/segment/segment.hpp"
#include "tsm/sim/task.hpp"

extern "C" double tsm_pic_check(const char* dmps, const char* task) {
  const tsm::DmpSet set = tsm::load_dmp_set(dmps);
  const tsm::RecordedMetric metric = tsm::init_metric(set, {});
  const tsm::LooCost cost(set, metric);
  const tsm::RecordedMetric refined = tsm::refine_metric(metric, cost, {}).metric;
  tsm::SegmentOptions options;
  options.threshold = 0.1;
  const tsm::RecordedMetric segmented = tsm::segment(set, refined, options).metric;
  tsm::Blender blender(set, segmented, set.dmps.front().query);
  Eigen::VectorXd y(static_cast<Eigen::Index>(set.dof_names.size()));
  blender.step(0.01, set.dmps.front().query, y);
  return y(0) + static_cast<double>(tsm::load_task(task)->query_names().size());
}
