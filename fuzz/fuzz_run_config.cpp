// libFuzzer target: the run configuration and hyperparameter parsers of the
// tools (apps/run.hpp run_spec_from_json, apps/algorithms.hpp
// apply_override and validate_algo_config).
//
// The first byte chooses what the rest is:
//   mode 0: a run's config.json           -> run_spec_from_json
//   mode 1: lines of key=value overrides  -> apply_override on a preset, then validate_algo_config
//   mode 2: an algorithm configuration    -> validate_algo_config
// and, for modes 1 and 2, the algorithm and preset.
#include "fuzz_support.hpp"

#include <aerograd/apps/algorithms.hpp>
#include <aerograd/apps/run.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace {

using nlohmann::json;

// nlohmann-json refuses to write a string that is not UTF-8 (json::type_error).
bool serialises(const json& j, std::string& text) {
  try {
    text = j.dump();
    return true;
  } catch (const json::exception&) {
    return false;
  }
}

// A run writes what it accepted into config.json: the text must be writable
// and must read back as the same run.
void check_run_spec(const json& doc) {
  ag::apps::RunSpec spec;
  if (!ag::fuzz::accepted([&] { spec = ag::apps::run_spec_from_json(doc); })) return;
  const json written = ag::apps::to_json(spec);
  std::string text;
  ag::fuzz::require(serialises(written, text), "an accepted run spec serialises as JSON");
  ag::apps::RunSpec reread;
  ag::fuzz::require(ag::fuzz::accepted([&] { reread = ag::apps::run_spec_from_json(json::parse(text)); }),
                    "the config.json of an accepted run spec reads back");
  ag::fuzz::require(ag::apps::to_json(reread) == written, "the config.json of an accepted run spec reads back unchanged");
}

// The configuration a run accepted is written into its config.json.
void check_algo_config(const std::string& algo, const json& config) {
  if (!ag::fuzz::accepted([&] { ag::apps::validate_algo_config(algo, config); })) return;
  std::string text;
  ag::fuzz::require(serialises(config, text), "an accepted algorithm configuration serialises as JSON");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const unsigned selector = data[0];
  const std::string_view rest(reinterpret_cast<const char*>(data) + 1, size - 1);
  const unsigned mode = selector % 3;
  const auto& algos = ag::apps::algorithm_names();
  const std::string& algo = algos[(selector / 3) % algos.size()];
  // Only the presets this algorithm has (tuned-lag: SAC and PPO).
  const auto& presets = ag::apps::algorithm_presets(algo);
  const std::string& preset = presets[(selector / 3 / algos.size()) % presets.size()];

  if (mode == 1) {
    json config = ag::apps::preset_config(algo, preset);
    std::size_t begin = 0;
    while (begin <= rest.size()) {
      std::size_t end = rest.find('\n', begin);
      if (end == std::string_view::npos) end = rest.size();
      const std::string line(rest.substr(begin, end - begin));
      ag::fuzz::accepted([&] { ag::apps::apply_override(config, line); });
      begin = end + 1;
    }
    check_algo_config(algo, config);
    return 0;
  }
  const json doc = json::parse(rest.begin(), rest.end(), nullptr, /*allow_exceptions=*/false);
  if (doc.is_discarded()) return 0;
  if (mode == 0)
    check_run_spec(doc);
  else
    check_algo_config(algo, doc);
  return 0;
}
