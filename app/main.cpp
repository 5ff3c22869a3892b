#include <csignal>

#include "app/cli.h"

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f, RLIMIT_FSIZE) raises SIGXFSZ, which would end the process
  // with a temporary file left half written; ignored, the write fails with EFBIG instead and
  // is an I/O error (exit 4) like a full disk, the temporary file removed.
  std::signal(SIGXFSZ, SIG_IGN);
  return cefm::run_cli(argc, argv);
}
