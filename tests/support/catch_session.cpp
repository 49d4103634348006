// SPDX-License-Identifier: BSD-3-Clause
#define CATCH_CONFIG_RUNNER
#include <catch2/catch.hpp>

#include "support/catch_session.hpp"

int tsm::test::run_catch(int argc, char** argv) { return Catch::Session().run(argc, argv); }
