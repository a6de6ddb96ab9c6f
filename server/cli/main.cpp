#include <CLI/CLI.hpp>

#include "Commands.hpp"

int main(int argc, char** argv) {
    return mantafsi::cli::runCommandLine(argc, argv);
}
