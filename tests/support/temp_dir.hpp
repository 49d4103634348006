// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// A fresh temporary folder, removed with everything in it at scope exit.
#include <string>

namespace tsm::test {

class TempDir {
 public:
  TempDir();
  ~TempDir();
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  const std::string& path() const { return path_; }
  // Writes `content` to path()/name and returns the full path.
  std::string write(const std::string& name, const std::string& content) const;

 private:
  std::string path_;
};

}  // namespace tsm::test
