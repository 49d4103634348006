// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// One rule for every choice among models (metric-init's kernels, ridges and matrices,
// metric-refine's second choice of kernels, segment's merges and boundary search):
// candidates are compared on paired errors, one per fold or held-out demonstration
// (lower is better), and one is worse than another only when a one-sided Wilcoxon
// signed-rank test at the 5 % level on the paired differences says so
// (wilcoxon_greater_p, stats.hpp; differences within `negligible` are ties, and ties
// are dropped). Ranks, not means: one fold cannot carry the verdict. A choice that
// changes a fitted model (segment's merges and boundary search, metric-refine's
// second choice of kernels) also asks that the difference matter: a margin of
// `material`, 1 % of the incumbent's mean error (where a blend is exact to rounding,
// every consistent difference is significant and none matters). metric-init's nested
// choice among candidates has no margin.
#include <cmath>
#include <cstddef>
#include <optional>
#include <vector>

#include "tsm/base/errors.hpp"
#include "tsm/base/stats.hpp"

namespace tsm {

class ModelSelector {
 public:
  static constexpr double level = 0.05;

  // The one-sided p-value that `errors` are higher than `reference`, paired.
  static double p_higher(const std::vector<double>& errors, const std::vector<double>& reference,
                         double negligible = 0) {
    if (errors.size() != reference.size())
      throw RunError("a model choice compares errors of " + std::to_string(errors.size()) + " and " +
                     std::to_string(reference.size()) + " folds; they must be paired");
    std::vector<double> diff(errors.size());
    for (std::size_t j = 0; j < diff.size(); ++j) {
      diff[j] = errors[j] - reference[j];
      if (std::fabs(diff[j]) <= negligible) diff[j] = 0;
    }
    return wilcoxon_greater_p(diff);
  }
  // Whether `errors` are higher than `reference` significantly and, in the mean, by
  // more than `margin`.
  static bool higher(const std::vector<double>& errors, const std::vector<double>& reference, double margin = 0,
                     double negligible = 0) {
    return p_higher(errors, reference, negligible) < level && mean(errors) - mean(reference) > margin;
  }
  // The margin of a material difference against the incumbent's errors.
  static double material(const std::vector<double>& incumbent) { return 0.01 * mean(incumbent); }

  // The simplest candidate not significantly worse than the lowest: `lowest` has the
  // lowest mean (ties keep the earlier); then, in order, each candidate simpler than
  // the one picked so far (a lower `simplicity`) whose errors are not significantly
  // higher than the lowest's becomes the pick. p[k] is set for the candidates tested.
  struct Choice {
    std::size_t lowest = 0, pick = 0;
    std::vector<std::optional<double>> p;
  };
  static Choice simplest_within(const std::vector<std::vector<double>>& errors, const std::vector<double>& means,
                                const std::vector<int>& simplicity, double negligible) {
    Choice choice;
    choice.p.resize(errors.size());
    for (std::size_t k = 1; k < means.size(); ++k)
      if (means[k] < means[choice.lowest]) choice.lowest = k;
    choice.pick = choice.lowest;
    for (std::size_t k = 0; k < errors.size(); ++k) {
      if (k == choice.lowest || simplicity[k] >= simplicity[choice.pick]) continue;
      choice.p[k] = p_higher(errors[k], errors[choice.lowest], negligible);
      if (!(*choice.p[k] < level)) choice.pick = k;
    }
    return choice;
  }
};

}  // namespace tsm
