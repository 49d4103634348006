// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The paper's simulated demonstrations fitted with the default DMP formulation, 100
// basis functions and the acceleration fit (fit_dmp_set's defaults; dmp-fit's choose
// the rollout fit and 400 here, see tests/dmp/test_fit.cpp): the common input of
// metric, blend and learning tests.
#include "tsm/dmp/fit.hpp"
#include "tsm/metric/metric_init.hpp"
#include "tsm/sim/paper_synthetic.hpp"

namespace tsm::test {

inline Dataset paper_dataset() {
  PaperSyntheticTask task;
  Dataset dataset;
  dataset.query_names = task.query_names();
  dataset.dof_names = task.dof_names();
  for (const GeneratedDemo& g : task.demonstrations(1)) {
    Demonstration d;
    d.id = g.entry.id;
    d.query = g.entry.query;
    d.trajectory = g.trajectory;
    dataset.demos.push_back(d);
  }
  return dataset;
}

inline const DmpSet& paper_dmps() {
  static const DmpSet set = fit_dmp_set(Formulation{}, 1e-9, paper_dataset());
  return set;
}

// metric-init's metrics of the paper set with the Gaussian kernel (paper eq. 1, whose
// cost has the analytic gradient) and the MDS matrix (the one refinement refines): one piece (pieces = 1) or pieces at 1, 2.5, 4 (3).
inline const RecordedMetric& paper_metric(int pieces) {
  static const RecordedMetric one = [] {
    MetricInitOptions o;
    o.kernel = Kernel::gaussian;
    o.shape = MetricShape::mds;
    return init_metric(paper_dmps(), o);
  }();
  static const RecordedMetric three = [] {
    MetricInitOptions o;
    o.times = {1.0, 2.5, 4.0};
    o.kernel = Kernel::gaussian;
    o.shape = MetricShape::mds;
    return init_metric(paper_dmps(), o);
  }();
  return pieces == 1 ? one : three;
}

}  // namespace tsm::test
