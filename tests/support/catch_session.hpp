// SPDX-License-Identifier: BSD-3-Clause
#pragma once
// Catch2's implementation is compiled once, in support/catch_session.cpp, for every
// test executable; each has its own main() that calls this.
namespace tsm::test {

// Catch::Session().run(argc, argv): the test cases of this executable, by the
// command line's test spec.
int run_catch(int argc, char** argv);

}  // namespace tsm::test
