#include "Commands.hpp"

#include <fstream>
#include <iostream>
#include <sstream>

#include <CLI/CLI.hpp>
#include <nlohmann/json.hpp>

#include "mantafsi/caseio/Presets.hpp"
#include "mantafsi/caseio/Validation.hpp"

namespace mantafsi::cli {

namespace {

constexpr const char* kExitCodesHelp =
    "Exit codes: 0 success, 1 invalid case, 2 usage error, 3 run failed (numerical), "
    "4 file error, 130 interrupted (partial result kept, marked incomplete).";

/// Reads a case argument: a file path, "-" for standard input, or "preset:NAME".
bool readCaseText(const std::string& arg, std::string& text, std::string& error) {
    if (arg.rfind("preset:", 0) == 0) {
        const auto preset = caseio::findPreset(arg.substr(7));
        if (!preset) {
            error = "no preset named '" + arg.substr(7) + "'; see `mantafsi presets`";
            return false;
        }
        text = std::string(preset->text);
        return true;
    }
    std::ostringstream os;
    if (arg == "-") {
        os << std::cin.rdbuf();
    } else {
        std::ifstream in(arg, std::ios::binary);
        if (!in) {
            error = "cannot read '" + arg + "'";
            return false;
        }
        os << in.rdbuf();
    }
    text = os.str();
    return true;
}

void printErrors(const caseio::ValidationReport& report, std::ostream& out) {
    for (const auto& e : report.errors) {
        out << (e.pointer.empty() ? std::string("(document)") : e.pointer) << ": " << e.message << '\n';
    }
}

int commandValidate(const std::string& caseArg, bool asJson) {
    std::string text, error;
    if (!readCaseText(caseArg, text, error)) {
        std::cerr << "mantafsi: " << error << '\n';
        return kExitIo;
    }
    const auto report = caseio::validateCaseText(text, caseio::ValidationLimits{});
    if (asJson) {
        nlohmann::json out = {{"valid", report.valid()}, {"errors", nlohmann::json::array()}};
        for (const auto& e : report.errors) out["errors"].push_back({{"pointer", e.pointer}, {"message", e.message}});
        if (report.valid()) {
            out["estimate"] = {{"coreSeconds", report.cost.coreSeconds}, {"steps", report.cost.steps},
                               {"panels", report.cost.panels}, {"particlesAtEnd", report.cost.particlesAtEnd},
                               {"memoryBytes", report.cost.memoryBytes}};
        }
        std::cout << out.dump(2) << '\n';
    } else if (report.valid()) {
        std::cout << "valid (" << report.cost.steps << " steps, " << report.cost.panels << " panels, estimated "
                  << report.cost.coreSeconds / 60.0 << " core-minutes)\n";
    } else {
        printErrors(report, std::cout);
        std::cout << report.errors.size() << (report.errors.size() == 1 ? " error\n" : " errors\n");
    }
    return report.valid() ? kExitOk : kExitInvalidCase;
}

int commandPresets(const std::string& name) {
    if (name.empty()) {
        for (const auto& p : caseio::presets()) std::cout << p.name << "\t" << p.description << '\n';
        return kExitOk;
    }
    const auto preset = caseio::findPreset(name);
    if (!preset) {
        std::cerr << "mantafsi: no preset named '" << name << "'; available:";
        for (const auto& p : caseio::presets()) std::cerr << ' ' << p.name;
        std::cerr << '\n';
        return kExitUsage;
    }
    std::cout << preset->text;
    return kExitOk;
}

}  // namespace

int runCommandLine(int argc, char** argv) {
    CLI::App app{"mantafsi: strongly coupled fluid-structure simulation of manta-ray-inspired robots"};
    app.footer(kExitCodesHelp);
    app.require_subcommand(1);
    app.set_version_flag("--version", std::string("mantafsi ") + MANTAFSI_VERSION);

    std::string caseArg;
    bool asJson = false;
    auto* validate = app.add_subcommand("validate", "Check a case (schema + physics sanity); prints errors or 'valid'");
    validate->add_option("CASE", caseArg, "Case file, '-' for standard input, or preset:NAME")->required();
    validate->add_flag("--json", asJson, "Print the report as JSON");

    std::string presetName;
    auto* presetsCmd = app.add_subcommand("presets", "List the bundled example cases, or print one");
    presetsCmd->add_option("NAME", presetName, "Preset to print");

    auto* schemaCmd = app.add_subcommand("schema", "Print the case JSON Schema");

    try {
        app.parse(argc, argv);
    } catch (const CLI::ParseError& e) {
        const int rc = app.exit(e);
        return rc == 0 ? kExitOk : kExitUsage;
    }
    try {
        if (*validate) return commandValidate(caseArg, asJson);
        if (*presetsCmd) return commandPresets(presetName);
        if (*schemaCmd) {
            std::cout << caseio::caseSchemaText();
            return kExitOk;
        }
    } catch (const std::exception& e) {
        std::cerr << "mantafsi: " << e.what() << '\n';
        return kExitIo;
    }
    return kExitUsage;
}

}  // namespace mantafsi::cli
