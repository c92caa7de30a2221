// gwrl: the single executable. Every subcommand lives in src/cli/.
#include "cli/command.h"

int main(int argc, char** argv) { return gwrl::cli::run_cli(argc, argv); }
