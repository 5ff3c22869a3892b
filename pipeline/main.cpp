#include "pipeline/cli.h"

int main(int argc, char** argv) { return cefm::run_cli(argc, argv); }
