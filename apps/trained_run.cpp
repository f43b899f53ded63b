#include "trained_run.hpp"

#include "algorithms.hpp"
#include "run_files.hpp"

#include <aerograd/nn/safetensors.hpp>

#include <stdexcept>

namespace ag::apps {

TrainedRun load_trained_run(const std::filesystem::path& run_dir) {
  namespace fs = std::filesystem;
  TrainedRun run;
  run.spec = read_complete_run(run_dir);  // its COMPLETE marker vouches for config.json
  if (run.spec.algo == "astar" || run.spec.algo == "random")
    throw std::invalid_argument(run_dir.string() + ": a run of '" + run.spec.algo +
                                "' has no trained weights (allowed: runs of sac, td3, crossq, redq, droq, ppo, dqn)");
  // An `eval` run holds no weights: those stay in the run it evaluated.
  if (run.spec.evaluates_weights())
    throw std::invalid_argument(run_dir.string() + ": an evaluation of " +
                                (run.spec.weights_from.empty() ? run.spec.weights_run : run.spec.weights_from) +
                                " holds no weights; use that run directory");
  if (!fs::exists(run_dir / "weights.safetensors"))
    throw std::invalid_argument(run_dir.string() + ": no weights.safetensors there");
  run.agent = make_agent(run.spec.algo, run.spec.algo_config, run.spec.seed, run.spec.train_env);
  // The file holds this agent's parameters and a header, nothing larger.
  nn::load_safetensors(run_dir / "weights.safetensors", run.agent->parameters(),
                       nn::max_safetensors_bytes(run.agent->parameters()));
  return run;
}

}  // namespace ag::apps
