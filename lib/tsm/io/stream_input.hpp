// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// The `blend --stream` input: one query update per line, `t q1 q2 ...`, separated
// by spaces, tabs or commas; blank lines and `#` comments are skipped.
#include <string>

#include <Eigen/Core>

namespace tsm {

// Parses one line into t and query (query.size() values expected). Returns false
// for a blank or comment line. Throws InputError("stdin", line, ...) otherwise.
bool parse_stream_line(const std::string& text, int line, double& t, Eigen::Ref<Eigen::VectorXd> query,
                       const std::string& source = "stdin");

}  // namespace tsm
