// aerograd: train, evaluate and study energy-aware drone navigation agents.
#include <cstdio>
#include <exception>
#include <stdexcept>
#include <string>

#include "aerograd_version.hpp"
#include "commands.hpp"
#include "run.hpp"

#include <aerograd/autograd/gemm.hpp>
#include <aerograd/rl/agent.hpp>

namespace {

// CLI11 only says "A subcommand is required" for a misspelt command; name it
// and the allowed ones instead. Returns an empty string when `name` is known.
std::string unknown_command_message(const CLI::App& app, const std::string& name) {
  std::string allowed;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; })) {
    if (sub->get_name() == name) return {};
    allowed += (allowed.empty() ? "" : ", ") + sub->get_name();
  }
  return "unknown command '" + name + "' (allowed: " + allowed + ")";
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"aerograd: energy-aware drone navigation with a small tape autodiff"};
  app.require_subcommand(1);
  const std::string arch = AEROGRAD_ARCH;
  app.set_version_flag("--version", std::string(AEROGRAD_VERSION) + " (" + AEROGRAD_GIT_COMMIT + ", " +
                                        (arch.empty() ? "the compiler's default -march" : "-march=" + arch) + ", " +
                                        AEROGRAD_COMPILER + ", GEMM " + ag::gemm::describe() + ")");
  ag::apps::register_train(app);
  ag::apps::register_eval(app);
  ag::apps::register_baseline(app);
  ag::apps::register_experiment(app);
  ag::apps::register_report(app);
  ag::apps::register_safety_report(app);
  ag::apps::register_archive(app);
  ag::apps::register_crashes(app);
  ag::apps::register_replay(app);
  ag::apps::register_export(app);
  if (argc > 1 && argv[1][0] != '-') {
    const std::string message = unknown_command_message(app, argv[1]);
    if (!message.empty()) {
      std::fprintf(stderr, "aerograd: error: %s\n", message.c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForVersion& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);  // prints CLI11's message naming the option
    return 2;
  } catch (const ag::apps::Interrupted& e) {
    // SIGTERM or SIGINT: the conventional 128 + signal (143, 130), after a checkpoint.
    std::fprintf(stderr, "aerograd: %s\n", e.what());
    return 128 + e.signal;
  } catch (const ag::rl::NonFiniteError& e) {
    // Not bad input: training diverged. The last good checkpoint is kept.
    std::fprintf(stderr, "aerograd: training diverged: %s\n", e.what());
    return 3;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aerograd: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
