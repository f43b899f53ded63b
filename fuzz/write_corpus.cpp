// Writes the seed corpus of the fuzz targets: valid inputs made by the
// project's own writers, so that the fuzzers start from what the loaders
// accept and reach their deeper checks. The committed fuzz/corpus/ is this
// program's output:  aerograd_fuzz_corpus fuzz/corpus
#include <aerograd/apps/algorithms.hpp>
#include <aerograd/apps/run.hpp>
#include <aerograd/env/drone_env.hpp>
#include <aerograd/env/scenario.hpp>
#include <aerograd/nn/safetensors.hpp>
#if __has_include(<nn/checkpoint.hpp>)
#include <aerograd/nn/checkpoint.hpp>
#define AEROGRAD_FUZZ_CHECKPOINT 1
#endif

#include <nlohmann/json.hpp>

#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

void write_text(const fs::path& file, const std::string& text) {
  std::ofstream out(file, std::ios::binary);
  out << text;
  if (!out) throw std::runtime_error(file.string() + ": write failed");
}

// The parameters fuzz_safetensors loads into: a 2x3 "w" and a 1x3 "b".
template <class T>
void write_safetensors(const fs::path& file, bool extra_tensor) {
  ag::Parameter<T> w("w", ag::Mat<T>(2, 3)), b("b", ag::Mat<T>(1, 3)), c("c", ag::Mat<T>(3, 1));
  w.value << 1, -2, 3.5, 0.25, 0, -1e-3;
  b.value << 0.5, 1, -0.5;
  c.value << 9, 8, 7;
  std::vector<ag::Parameter<T>*> params = {&w, &b};
  if (extra_tensor) params.push_back(&c);
  ag::nn::save_safetensors(file, params, {{"algo", "sac"}, {"format", "pt"}});
}

// fuzz_run_config's first byte: mode + 3 * algorithm index + 12 * preset index.
std::string selector(int mode, std::size_t algo, std::size_t preset) {
  return std::string(1, static_cast<char>(mode + 3 * static_cast<int>(algo) + 12 * static_cast<int>(preset)));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  try {
    for (const char* target : {"safetensors", "scenario", "run_config", "run_spec", "set_override"})
      fs::create_directories(out / target);
#ifdef AEROGRAD_FUZZ_CHECKPOINT
    // Checkpoints: one entry of every dtype, an empty one, and strings.
    fs::create_directories(out / "checkpoint");
    {
      ag::nn::StateDict state("seed");
      const float f32[] = {1.5f, -2.0f, 0.0f, 3.25f, 1e-3f, -7.0f};
      const double f64[] = {0.1, -0.2, 1e10};
      const std::int64_t i64[] = {-3, 4};
      const std::uint64_t u64[] = {0, 42, 1ULL << 40};
      const std::uint8_t u8[] = {0, 1, 255, 7};
      state.put("actor.0.weight", ag::nn::DType::F32, f32, 2, 3);
      state.put("critic.log_alpha", ag::nn::DType::F64, f64, 3, 1);
      state.put("rng.state", ag::nn::DType::U64, u64, 1, 3);
      state.put("replay.actions", ag::nn::DType::I64, i64, 2, 1);
      state.put("replay.flags", ag::nn::DType::U8, u8, 2, 2);
      state.put("replay.empty", ag::nn::DType::F32, f32, 0, 3);
      state.put_string("algo", "sac");
      state.put_string("step", "1000");
      write_text(out / "checkpoint" / "every_dtype.agckpt", ag::nn::serialize_checkpoint(state));
      ag::nn::StateDict empty("seed");
      write_text(out / "checkpoint" / "empty.agckpt", ag::nn::serialize_checkpoint(empty));
    }
#endif

    write_safetensors<float>(out / "safetensors" / "f32_w_b.safetensors", false);
    write_safetensors<double>(out / "safetensors" / "f64_w_b.safetensors", false);
    write_safetensors<float>(out / "safetensors" / "f32_w_b_extra.safetensors", true);

    // Scenarios: the default arena of one reset, and a moving, configured one.
    ag::env::Scenario still;
    still.seed = 42;
    still.layout = [&] {
      ag::env::DroneEnv env(still.config, still.seed);
      env.reset();
      return env.initial_layout();
    }();
    write_text(out / "scenario" / "default_reset.json", ag::env::scenario_to_json(still).dump(2));
    ag::env::Scenario moving;
    moving.config.n_obstacles = 3;
    moving.config.obstacle_speed = 0.5;
    moving.config.wind_sigma = 0.2;
    moving.config.sensor_noise = 0.01;
    moving.config.max_steps = 50;
    moving.config.domain_randomisation = true;
    moving.seed = 7;
    moving.layout = [&] {
      ag::env::DroneEnv env(moving.config, moving.seed);
      env.reset();
      return env.initial_layout();
    }();
    write_text(out / "scenario" / "moving_configured.json", ag::env::scenario_to_json(moving).dump(2));

    // Run specs (mode 0): a training run with a robustness evaluation, and a baseline.
    ag::apps::RunSpec train;
    train.algo_config = ag::apps::preset_config("sac", "paper");
    train.eval_env.sensor_noise = 0.05;
    ag::env::EnvConfig windy;
    windy.wind_sigma = 0.5;
    train.extra_evals.emplace_back("wind05", windy);
    write_text(out / "run_config" / "run_sac.json", selector(0, 0, 0) + ag::apps::to_json(train).dump(2));
    ag::apps::RunSpec baseline;
    baseline.algo = "astar";
    baseline.steps = 0;
    write_text(out / "run_config" / "run_astar.json", selector(0, 0, 0) + ag::apps::to_json(baseline).dump(2));

    // fuzz_run_spec: spec files as `run --spec` reads them (the plan files of a
    // study, a run's config.json): a training run with a robustness evaluation,
    // a baseline, an evaluation of trained weights, each learned algorithm's.
    write_text(out / "run_spec" / "sac_with_extra_eval.json", ag::apps::to_json(train).dump(2));
    write_text(out / "run_spec" / "astar.json", ag::apps::to_json(baseline).dump(2));
    ag::apps::RunSpec evaluation = train;
    evaluation.steps = 0;
    evaluation.eval_every = 0;
    evaluation.extra_evals.clear();
    evaluation.weights_from = "runs/sac_paper_s42";
    write_text(out / "run_spec" / "eval_of_weights.json", ag::apps::to_json(evaluation).dump(2));
    for (const auto& algo : {"td3", "ppo", "dqn"}) {
      ag::apps::RunSpec spec;
      spec.algo = algo;
      spec.preset = "tuned";
      spec.steps = 300;
      spec.algo_config = ag::apps::preset_config(algo, "tuned");
      write_text(out / "run_spec" / (std::string(algo) + "_tuned.json"), ag::apps::to_json(spec).dump(2));
    }

    const auto& algos = ag::apps::algorithm_names();
    const auto& presets = ag::apps::preset_names();
    // fuzz_set_override: bit 0 train (0) or study (1), then the algorithm
    // (train: its index; study: a bit mask of --algos), bit 7 the preset:
    // paper or tuned, the two every algorithm has.
    for (std::size_t p = 0; p < 2; ++p) {
      for (std::size_t a = 0; a < algos.size(); ++a) {
        const json config = ag::apps::preset_config(algos[a], presets[p]);
        std::string train_sets, study_sets;
        for (const auto& [key, value] : config.items()) {
          train_sets += key + "=" + value.dump() + "\n";
          study_sets += algos[a] + "." + key + "=" + value.dump() + "\n";
        }
        const char train_selector = static_cast<char>((a << 1) | (p << 7));
        const char study_selector = static_cast<char>(1u | (15u << 1) | (p << 7));
        write_text(out / "set_override" / ("train_" + algos[a] + "_" + presets[p] + ".txt"),
                   std::string(1, train_selector) + train_sets);
        write_text(out / "set_override" / ("study_" + algos[a] + "_" + presets[p] + ".txt"),
                   std::string(1, study_selector) + study_sets);
      }
    }
    write_text(out / "set_override" / "train_astar_none.txt", std::string(1, static_cast<char>(4 << 1)));
    write_text(out / "set_override" / "train_dqn_twice.txt",
               std::string(1, static_cast<char>(3 << 1)) + "gamma=0.9\ngamma=0.8\n");
    for (std::size_t a = 0; a < algos.size(); ++a) {
      for (std::size_t p = 0; p < presets.size(); ++p) {
        const json config = ag::apps::preset_config(algos[a], presets[p]);
        const std::string stem = algos[a] + "_" + presets[p];
        // Mode 2: the preset itself; mode 1: one override of each kind it has.
        write_text(out / "run_config" / ("config_" + stem + ".json"), selector(2, a, p) + config.dump(2));
        std::string overrides;
        for (const auto& [key, value] : config.items()) {
          if (value.is_number_integer())
            overrides += key + "=" + std::to_string(value.get<long>() + 1) + "\n";
          else if (value.is_number())
            overrides += key + "=" + json(value.get<double>() * 0.5).dump() + "\n";
          else
            overrides += key + "=" + value.dump() + "\n";
        }
        write_text(out / "run_config" / ("overrides_" + stem + ".txt"), selector(1, a, p) + overrides);
      }
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "aerograd_fuzz_corpus: %s\n", e.what());
    return 1;
  }
  return 0;
}
