// SPDX-License-Identifier: BSD-3-Clause
// base/names: one name table per enum, for the readers, the writers, the tools and Python.
#include <catch2/catch.hpp>

#include "tsm/base/errors.hpp"
#include "tsm/base/names.hpp"
#include "tsm/dmp/formulation.hpp"
#include "tsm/metric/metric.hpp"
#include "tsm/metric/provenance.hpp"
#include "tsm/refine/parameters.hpp"
#include "tsm/refine/refine.hpp"

namespace {
// Every row's name reads back as its value, the names are distinct, and the list
// names them all in order.
template <class Table>
void round_trips(const Table& table) {
  std::string list;
  for (std::size_t k = 0; k < table.rows().size(); ++k) {
    const auto& [value, name] = table.rows()[k];
    CHECK(table.find(name) == value);
    CHECK(std::string(table.name(value)) == name);
    list += std::string(k == 0 ? "" : k + 1 == table.rows().size() ? " or " : ", ") + name;
  }
  CHECK(table.list() == list);
  CHECK_FALSE(table.find(""));
  CHECK_FALSE(table.find(std::string(table.rows()[0].second) + " "));
}
}  // namespace

TEST_CASE("every name table round-trips and lists its names", "[base][names]") {
  round_trips(tsm::kernel_names);
  round_trips(tsm::bandwidth_rule_names);
  round_trips(tsm::matrix_names);
  round_trips(tsm::algorithm_names);
  round_trips(tsm::normalization_names);
  round_trips(tsm::formulation_names);
  round_trips(tsm::QueryBinding::to_names);
  round_trips(tsm::QueryBinding::transport_names);
}

TEST_CASE("a name table parses, and refuses any other text by its names", "[base][names]") {
  CHECK(tsm::kernel_names.parse("local-linear", "--kernel") == tsm::Kernel::local_linear);
  CHECK_THROWS_WITH(tsm::kernel_names.parse("Gaussian", "--kernel"),
                    "--kernel: expected gaussian, local-linear or local-quadratic, got \"Gaussian\"");
  CHECK(tsm::algorithm_names.list() == "power, pi2, pg, cmaes or lbfgs");
  CHECK(tsm::matrix_names.list("loo") == "loo, mds or standardized");
  CHECK_THROWS_AS(tsm::formulation_names.parse("linear", "--formulation"), tsm::UsageError);
}
