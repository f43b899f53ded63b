// libFuzzer target: a run spec as `aerograd run --spec` reads it
// (apps/run.hpp read_run_spec, without the file): the text parsed with the
// tool's JSON limits (at most 64 deep, each key once), run_spec_from_json,
// the hyperparameters of a training run validated, and the memory of its
// agent checked. fuzz_run_config's mode 0 gives run_spec_from_json a JSON
// value parsed without those limits; this target is the spec file itself.
//
// What an accepted spec promises:
//   - the config.json a run writes of it (to_json, dump(2)) reads back, through
//     the same reader, as the same run;
//   - its identity is stable: normalised_config reads back as itself, and the
//     hash of the written config.json is the spec's own.
#include "fuzz_support.hpp"

#include <aerograd/apps/algorithms.hpp>
#include <aerograd/apps/run.hpp>
#include <aerograd/apps/run_files.hpp>

#include <nlohmann/json.hpp>

#include <cstddef>
#include <cstdint>
#include <string>

namespace {

using nlohmann::json;

// read_run_spec's steps on a text.
ag::apps::RunSpec read_spec_text(const std::string& text) {
  ag::apps::RunSpec spec = ag::apps::run_spec_from_json(ag::apps::parse_json_text(text, "spec"));
  if (spec.trains()) ag::apps::validate_algo_config(spec.algo, spec.algo_config);
  return spec;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  ag::apps::RunSpec spec;
  if (!ag::fuzz::accepted([&] { spec = read_spec_text(text); })) return 0;
  if (spec.trains()) ag::fuzz::accepted([&] { ag::apps::check_agent_memory(spec.algo, spec.algo_config); });

  const json written = ag::apps::to_json(spec);
  std::string config_json;
  ag::fuzz::require(ag::fuzz::accepted([&] { config_json = written.dump(2); }),
                    "an accepted run spec serialises as JSON");
  ag::apps::RunSpec reread;
  ag::fuzz::require(ag::fuzz::accepted([&] { reread = read_spec_text(config_json); }),
                    "the config.json of an accepted run spec reads back");
  ag::fuzz::require(ag::apps::to_json(reread) == written, "the config.json of an accepted run spec reads back unchanged");

  json identity;
  ag::fuzz::require(ag::fuzz::accepted([&] { identity = ag::apps::normalised_config(written); }),
                    "an accepted run spec has a normalised configuration");
  json again;
  ag::fuzz::require(ag::fuzz::accepted([&] { again = ag::apps::normalised_config(identity); }),
                    "a normalised configuration reads back as a run configuration");
  ag::fuzz::require(again == identity, "normalising a normalised configuration changes nothing");
  ag::fuzz::require(ag::apps::config_hash(json::parse(config_json)) == ag::apps::config_hash(written),
                    "the written config.json hashes as the spec it was written from");
  return 0;
}
