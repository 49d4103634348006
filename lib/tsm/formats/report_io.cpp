// SPDX-License-Identifier: BSD-3-Clause
#include "tsm/formats/report_io.hpp"

#include <type_traits>
#include <variant>
#include <vector>

namespace tsm {

Json report_to_json(const TaskReport& report) {
  Json out = Json::object();
  out["format"] = "tsm-report";
  out["version"] = 1;
  out["task"] = report.task;
  out["query"] = std::vector<double>(report.query.data(), report.query.data() + report.query.size());
  out["cost"] = report.cost;
  out["success"] = report.success;
  Json measures = Json::object();
  for (const auto& [name, value] : report.measures)
    measures[name] = std::visit(
        [](const auto& v) -> Json {
          if constexpr (std::is_same_v<std::decay_t<decltype(v)>, std::monostate>)
            return nullptr;
          else
            return v;
        },
        value);
  out["measures"] = measures;
  return out;
}

}  // namespace tsm
