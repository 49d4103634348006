// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The blend as a streaming controller (blend --stream): query updates in, setpoints
// out. The input has one query update per line, `t q1 q2 ...`, separated by spaces,
// tabs or commas; blank lines and `#` comments are skipped.
#include <istream>
#include <functional>
#include <optional>
#include <ostream>
#include <string>

#include <Eigen/Core>

#include "tsm/blend/blend.hpp"

namespace tsm {

// Parses one line into t and query (query.size() values expected). Returns false
// for a blank or comment line. Throws InputError("stdin", line, ...) otherwise.
bool parse_stream_line(const std::string& text, int line, double& t, Eigen::Ref<Eigen::VectorXd> query,
                       const std::string& source = "stdin");

// Reads query updates from `in` (`t q` means the query is q from time t on) and writes
// `t y1 y2 ...` setpoints to `out`, flushed line by line: for each update, the
// setpoints (with BlendOptions::uncertainty, the band's values after them: `t y1 ...
// sd1 ...`) on the control grid k dt up to t (those before t with the query in force
// before), and at the end of the input the rest up to the end of the movement; an
// update after the movement's end gets one line, its time and the last setpoint held.
// `query` is the query at t = 0 (unset: the first update's). InputError naming `source`
// and the line for a bad line, time going backwards, or no query at all.
// `on_query`, when set, is called with the time and the query each time a query comes
// into force (the first, then every update that changes it), before its setpoints: the
// tool's extrapolation check, which may warn or throw.
// The Blender rolls the demonstrations out while the stream runs
// (BlendOptions::streamed_rollouts) on options.threads - 1 worker threads (at least
// one), leaving a core to the loop: the first setpoint comes before the last node.
void stream_blend(const DmpSet& set, const Metric& metric, std::optional<Eigen::VectorXd> query, double dt,
                  const BlendOptions& options, std::istream& in, std::ostream& out,
                  const std::string& source = "stdin",
                  const std::function<void(double, const Eigen::VectorXd&)>& on_query = {});

}  // namespace tsm
