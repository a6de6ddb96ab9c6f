#include "ServiceCommands.hpp"

#include "mantafsi/runner/RenderImage.hpp"
#include "mantafsi/runner/Runner.hpp"
#include "mantafsi/service/ServiceCli.hpp"

namespace mantafsi::cli {

void registerServiceCommands(CLI::App& app, int& exitCode) {
    service::addServiceCommands(app, &runner::runCase, &runner::renderSnapshotImage, exitCode);
}

}  // namespace mantafsi::cli
