#pragma once

namespace CLI {
class App;
}

namespace mantafsi::cli {

/// Registers `mantafsi serve` and `mantafsi token create` (server/service) with the production
/// solver, runner::runCase. When one of them runs, its exit code is stored in `exitCode`.
void registerServiceCommands(CLI::App& app, int& exitCode);

}  // namespace mantafsi::cli
