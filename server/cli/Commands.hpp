#pragma once

namespace mantafsi::cli {

/// Process exit codes of the `mantafsi` program (documented in --help and the README).
enum ExitCode : int {
    kExitOk = 0,           ///< Success (or "valid").
    kExitInvalidCase = 1,  ///< The case failed validation; errors printed.
    kExitUsage = 2,        ///< Wrong command-line usage.
    kExitRunFailed = 3,    ///< The run failed numerically; partial results are kept, marked failed.
    kExitIo = 4,           ///< A file could not be read or written.
    kExitInterrupted = 130 ///< Stopped by Ctrl-C / SIGTERM; partial results kept, marked incomplete.
};

/// Parses the command line and runs the chosen subcommand; returns the exit code.
int runCommandLine(int argc, char** argv);

}  // namespace mantafsi::cli
