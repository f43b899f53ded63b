// libFuzzer target: the scenario loader (env/scenario.hpp load_scenario) on
// arbitrary file contents, and the promise of save_scenario that a saved
// scenario loads again as the same scenario.
//
// load_scenario reads a file, so each input is written to a per-process
// temporary file first (removed at exit).
#include "fuzz_support.hpp"

#include <aerograd/env/scenario.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>
#include <unistd.h>

namespace {

namespace fs = std::filesystem;

struct TempFiles {
  fs::path input, saved;
  TempFiles() {
    const char* dir = std::getenv("TMPDIR");
    std::string name = std::string(dir && *dir ? dir : "/tmp") + "/aerograd-fuzz-scenario-XXXXXX";
    const int fd = ::mkstemp(name.data());
    ag::fuzz::require(fd >= 0, "a temporary file can be created (set TMPDIR to a writable folder)");
    ::close(fd);
    input = name;
    saved = name + ".saved.json";
  }
};

const TempFiles& temp_files() {
  static const TempFiles files;
  static const bool cleanup = [] {
    std::atexit([] {
      std::error_code ignored;
      fs::remove(temp_files().input, ignored);
      fs::remove(temp_files().saved, ignored);
    });
    return true;
  }();
  (void)cleanup;
  return files;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const TempFiles& files = temp_files();
  {
    std::ofstream out(files.input, std::ios::binary | std::ios::trunc);
    out.write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
    ag::fuzz::require(static_cast<bool>(out), "the input can be written to the temporary file");
  }
  ag::env::Scenario scenario;
  if (!ag::fuzz::accepted([&] { scenario = ag::env::load_scenario(files.input); })) return 0;

  ag::env::Scenario reloaded;
  ag::fuzz::require(ag::fuzz::accepted([&] {
                      ag::env::save_scenario(scenario, files.saved);
                      reloaded = ag::env::load_scenario(files.saved);
                    }),
                    "a scenario the loader accepted loads again after saving");
  ag::fuzz::require(ag::env::scenario_to_json(reloaded) == ag::env::scenario_to_json(scenario),
                    "a saved scenario loads again unchanged");
  return 0;
}
