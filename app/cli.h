// The `cefm` command line: subcommands, their options, and the exit codes shared by all.
#pragma once

#include <cefm/error.h>

namespace cefm {

// Exit codes, the same for every subcommand (documented in README.md); a cefm::Error's kind
// maps to one by cefm::exit_code.
enum ExitCode : int {
  kExitOk = 0,
  kExitSomeFailed = 1,  // a batch finished with some inputs failed
  kExitUsage = 2,
  kExitInvalidInput = 3,
  kExitIo = 4,
  kExitInternal = 5,
};

int run_cli(int argc, char** argv);

}  // namespace cefm
