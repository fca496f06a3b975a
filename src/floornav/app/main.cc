#include "floornav/app/command.h"

int main(int argc, char** argv) { return floornav::app::RunCli(argc, argv); }
