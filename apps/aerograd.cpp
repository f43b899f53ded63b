// aerograd: train, evaluate and study energy-aware drone navigation agents.
#include <cstdio>
#include <exception>
#include <stdexcept>

#include "commands.hpp"

int main(int argc, char** argv) {
  CLI::App app{"aerograd: energy-aware drone navigation with a small tape autodiff"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string(AEROGRAD_VERSION) + " (" + AEROGRAD_GIT_COMMIT + ")");
  ag::apps::register_replay(app);
  ag::apps::register_baseline(app);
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
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aerograd: error: %s\n", e.what());
    return 2;
  }
  return 0;
}
