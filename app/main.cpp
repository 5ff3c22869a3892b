#include <csignal>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include "app/cli.h"

int main(int argc, char** argv) {
  // A file-size limit (ulimit -f, RLIMIT_FSIZE) raises SIGXFSZ, which would end the process
  // with a temporary file left half written; ignored, the write fails with EFBIG instead and
  // is an I/O error (exit 4) like a full disk, the temporary file removed.
  std::signal(SIGXFSZ, SIG_IGN);
#if defined(__GLIBC__)
  // glibc returns freed memory to the system eagerly: blocks of 128 KiB and more are mapped
  // and unmapped one by one, and the top of the heap is trimmed as soon as 128 KiB there are
  // free. The method allocates per step and per part, so its buffers would page-fault in
  // afresh each time (a third of the page faults of `cefm segment` on a 10K-face mesh, and
  // about a tenth of its time). Blocks below 32 MiB come from the heap, and up to 64 MiB of
  // free heap is kept for the next ones.
  mallopt(M_MMAP_THRESHOLD, 32 << 20);
  mallopt(M_TRIM_THRESHOLD, 64 << 20);
#endif
  return cefm::run_cli(argc, argv);
}
