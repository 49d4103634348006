// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The options metric-refine and segment share: the cost, the algorithm and the
// search. Adds them to an app; after parsing, builds the library's option structs.
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "tsm/dmp/dmp.hpp"
#include "tsm/refine/costs.hpp"
#include "tsm/refine/refine.hpp"

namespace tsm::tool {

class RefineCli {
 public:
  void add_to(CLI::App& app);
  // The cost spec (queries read and checked against the DMP set).
  CostSpec cost(const DmpSet& set) const;
  // The refine options; the default algorithm depends on whether the cost is differentiable.
  RefineOptions refine(bool differentiable_cost) const;
  bool algorithm_given() const { return !algorithm_.empty(); }

 private:
  std::string algorithm_, cost_name_ = "loo", task_path_, queries_path_, query_text_, command_,
      normalization_ = "trace";
  std::optional<int> iterations_;
  RefineOptions options_;
  double timeout_ = 60;
  bool refine_all_ = false;
};

}  // namespace tsm::tool
