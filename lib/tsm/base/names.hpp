// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// One name table per enum: the spelling of every value, used alike by the file
// readers and writers, the tools' options and the Python module, so that a new value
// is one row and no reader, writer or message lists the names by hand.
#include <array>
#include <cstddef>
#include <optional>
#include <string>
#include <string_view>
#include <utility>

#include "tsm/base/errors.hpp"

namespace tsm {

template <class E, std::size_t N>
class NameTable {
 public:
  using Row = std::pair<E, const char*>;
  constexpr explicit NameTable(std::array<Row, N> rows) : rows_(rows) {}

  // The name of `value` (every value of the enum has a row).
  const char* name(E value) const {
    for (const Row& r : rows_)
      if (r.first == value) return r.second;
    throw RunError("a value without a name in its name table");
  }
  // The value of `name`; unset for any other text.
  std::optional<E> find(std::string_view name) const {
    for (const Row& r : rows_)
      if (name == r.second) return r.first;
    return std::nullopt;
  }
  // The value of `name`, else a UsageError: "WHAT: expected a, b or c, got "x"".
  E parse(std::string_view name, const std::string& what) const {
    if (const std::optional<E> value = find(name)) return *value;
    throw UsageError(what + ": expected " + list() + ", got \"" + excerpt(name) + "\"");
  }
  // "a, b or c", with `first` before them ("loo, a, b or c").
  std::string list(std::string_view first = {}) const {
    std::string out(first);
    for (std::size_t k = 0; k < N; ++k)
      out += std::string(out.empty() ? "" : k + 1 == N ? " or " : ", ") + rows_[k].second;
    return out;
  }
  const std::array<Row, N>& rows() const { return rows_; }

 private:
  std::array<Row, N> rows_;
};

}  // namespace tsm
