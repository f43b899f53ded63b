// aerograd safety-report ROOT: the safety group's report (safety.md and its
// trade-off figure; apps/report/safety.hpp).
#include "commands.hpp"
#include "report/safety.hpp"

#include <cstdio>
#include <memory>

namespace ag::apps {

void register_safety_report(CLI::App& app) {
  struct Options {
    std::string root, out;
    bool no_figures = false;
  };
  auto o = std::make_shared<Options>();
  CLI::App* cmd = app.add_subcommand(
      "safety-report", "Write the safety group's report (safety.md, figures/safety_tradeoff.*) of a study root");
  cmd->add_option("root", o->root, "Root directory of the study (its runs in ROOT/safety/)")
      ->check(non_empty_path())
      ->required();
  cmd->add_option("--out", o->out, "Directory of safety.md and figures/ (default ROOT); its other files are kept")
      ->check(non_empty_path());
  cmd->add_flag("--no-figures", o->no_figures, "Write the figure's data and script but do not run gnuplot");
  cmd->callback([o] {
    const auto md = report::write_safety_report(o->root, o->out.empty() ? o->root : o->out, !o->no_figures);
    std::printf("%s\n", md.string().c_str());
  });
}

}  // namespace ag::apps
