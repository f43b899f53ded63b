#pragma once
// Each subcommand of the `aerograd` tool lives in its own cmd_*.cpp and adds
// itself to the app here. A command reports bad input by throwing
// std::invalid_argument (or std::runtime_error for files); main() turns that
// into a one-line message and exit code 2.
#include <CLI/CLI.hpp>

namespace ag::apps {

void register_replay(CLI::App& app);
void register_baseline(CLI::App& app);
void register_train(CLI::App& app);
void register_eval(CLI::App& app);
void register_experiment(CLI::App& app);  // also registers `run`
void register_report(CLI::App& app);
void register_archive(CLI::App& app);
void register_export(CLI::App& app);

}  // namespace ag::apps
