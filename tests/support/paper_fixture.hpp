#pragma once
// The paper's simulated demonstrations fitted with the default DMP formulation:
// the common input of metric, blend and learning tests.
#include "tsm/dmp/fit.hpp"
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

}  // namespace tsm::test
