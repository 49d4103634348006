// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/sim/report.hpp"

#include <variant>

#include "tsm/base/errors.hpp"

namespace tsm {

const TaskReport::Value& TaskReport::measure(const std::string& name) const {
  for (const auto& [n, value] : measures)
    if (n == name) return value;
  throw UsageError("the " + task + " report has no measure `" + name + "`");
}

double TaskReport::number(const std::string& name) const {
  const Value& value = measure(name);
  if (const auto* d = std::get_if<double>(&value)) return *d;
  if (const auto* i = std::get_if<int>(&value)) return *i;
  if (const auto* b = std::get_if<bool>(&value)) return *b ? 1.0 : 0.0;
  throw UsageError("the " + task + " report's measure `" + name + "` has no value");
}

}  // namespace tsm
