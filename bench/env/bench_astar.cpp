// The A* + P-controller baseline: whole episodes per second (plan, control and
// environment steps) and the planner alone per call. The arenas are drawn once
// up front by DroneEnv::reset and replayed with reset_to, so the timing holds
// the baseline's work and not the layout sampling.
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cstdint>
#include <vector>

#include <aerograd/env/astar.hpp>
#include <aerograd/env/drone_env.hpp>

namespace {

constexpr int kArenaCount = 256;

void add_context() {
  benchmark::AddCustomContext("aerograd_native", AEROGRAD_NATIVE_BUILD ? "yes" : "no");
}

std::vector<ag::env::Layout> draw_arenas(const ag::env::EnvConfig& config) {
  ag::env::DroneEnv env(config, 7);
  std::vector<ag::env::Layout> arenas;
  for (int i = 0; i < kArenaCount; ++i) {
    env.reset();
    arenas.push_back(env.initial_layout());
  }
  return arenas;
}

void BM_AStarEpisode(benchmark::State& state) {
  ag::env::EnvConfig config;
  config.n_obstacles = static_cast<int>(state.range(0));
  const std::vector<ag::env::Layout> arenas = draw_arenas(config);
  ag::env::DroneEnv env(config, 7);
  std::int64_t steps = 0, successes = 0;
  std::size_t next = 0;
  for (auto _ : state) {
    env.reset_to(arenas[next]);
    next = (next + 1) % arenas.size();
    const ag::env::EpisodeOutcome outcome = ag::env::run_astar_episode(env);
    benchmark::DoNotOptimize(outcome.episode_return);
    steps += outcome.length;
    successes += outcome.success ? 1 : 0;
  }
  state.SetItemsProcessed(state.iterations());  // items = episodes
  state.counters["steps_per_s"] = benchmark::Counter(static_cast<double>(steps), benchmark::Counter::kIsRate);
  state.counters["success"] =
      static_cast<double>(successes) / static_cast<double>(std::max<std::int64_t>(1, state.iterations()));
}

void BM_AStarPlan(benchmark::State& state) {
  ag::env::EnvConfig config;
  config.n_obstacles = static_cast<int>(state.range(0));
  const std::vector<ag::env::Layout> arenas = draw_arenas(config);
  std::int64_t expanded = 0;
  std::size_t next = 0;
  for (auto _ : state) {
    const auto path = ag::env::plan_grid_path(arenas[next], config.obstacle_radius);
    next = (next + 1) % arenas.size();
    if (path) expanded += path->expanded;
    benchmark::DoNotOptimize(path);
  }
  state.SetItemsProcessed(state.iterations());  // items = plans
  state.counters["expanded_per_plan"] =
      static_cast<double>(expanded) / static_cast<double>(std::max<std::int64_t>(1, state.iterations()));
}

BENCHMARK(BM_AStarEpisode)->Arg(8)->Arg(30)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_AStarPlan)->Arg(8)->Arg(30)->Unit(benchmark::kMicrosecond);

}  // namespace

int main(int argc, char** argv) {
  add_context();
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
