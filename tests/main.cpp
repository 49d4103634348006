// SPDX-License-Identifier: BSD-3-Clause
// The unit tests' main.
#include "support/catch_session.hpp"

int main(int argc, char** argv) { return tsm::test::run_catch(argc, argv); }
