#include "app/cli.h"

int main(int argc, char** argv) { return cefm::run_cli(argc, argv); }
