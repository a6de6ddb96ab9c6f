#pragma once

#include "mantafsi/jobs/JobQueue.hpp"

namespace CLI {
class App;
}

namespace mantafsi::service {

/// Adds the `serve` and `token create` subcommands to a CLI11 app. When one of them is chosen,
/// its callback runs it (during app.parse) and stores the process exit code in `exitCode`;
/// otherwise `exitCode` is left alone. `executor` runs each job (runner::runCase in mantafsi),
/// `renderExecutor` each on-demand render (runner::renderSnapshotImage).
void addServiceCommands(CLI::App& app,
                        jobs::Executor executor,
                        jobs::RenderExecutor renderExecutor,
                        int& exitCode);

}  // namespace mantafsi::service
