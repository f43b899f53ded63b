// TD3 at the paper's sizes (actor 16-128-128-3 tanh, critics 19-128-128-1),
// float, batch 64: microseconds per update averaged over the policy-delay
// cycle (every update steps the critics, every second one also the actor and
// the three targets), and one-observation actor inference. The context lists
// the true parameter counts.
#include <benchmark/benchmark.h>

#include <rl/td3.hpp>

#include <string>

namespace {

void fill_buffer(ag::rl::Td3Agent& agent, int n) {
  ag::Rng rng(99);
  for (int k = 0; k < n; ++k) {
    Eigen::Matrix<double, 16, 1> s, s2;
    for (int i = 0; i < 16; ++i) {
      s(i) = rng.uniform(-1, 1);
      s2(i) = rng.uniform(-1, 1);
    }
    const Eigen::Vector3d a(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    agent.buffer().add(s, a, rng.normal(), s2, k % 50 == 0, k % 400 == 399);
  }
}

void add_context() {
  benchmark::AddCustomContext("aerograd_native", AEROGRAD_NATIVE_BUILD ? "yes" : "no");
  ag::rl::Td3Agent agent(ag::rl::Td3Config::paper(), 0);
  const long actor = agent.actor().num_parameters(), critic = agent.q1().num_parameters();
  benchmark::AddCustomContext("params_td3_actor_16_128_128_3", std::to_string(actor));
  benchmark::AddCustomContext("params_td3_critic_19_128_128_1", std::to_string(critic));
  benchmark::AddCustomContext("params_td3_trainable", std::to_string(actor + 2 * critic));
  benchmark::AddCustomContext("params_td3_with_targets", std::to_string(2 * actor + 4 * critic));
}

void BM_Td3Update(benchmark::State& state) {
  ag::rl::Td3Agent agent(ag::rl::Td3Config::paper(), 1);
  fill_buffer(agent, 5000);
  for (int k = 0; k < 20; ++k) agent.update();
  for (auto _ : state) agent.update();
}

void BM_Td3TrainingStep(benchmark::State& state) {
  ag::rl::Td3Agent agent(ag::rl::Td3Config::paper(), 2);
  ag::env::DroneEnv env(ag::env::EnvConfig{}, 2);
  agent.train(env, agent.config().warmup + 100, {});
  for (auto _ : state) agent.train(env, 1, {});
  state.SetItemsProcessed(state.iterations());
}

void BM_Td3ActDeterministic(benchmark::State& state) {
  ag::rl::Td3Agent agent(ag::rl::Td3Config::paper(), 4);
  ag::env::DroneEnv env(ag::env::EnvConfig{}, 4);
  const ag::env::Observation obs = env.reset().obs;
  for (auto _ : state) {
    const ag::env::Vec3 a = agent.act_deterministic(obs);
    benchmark::DoNotOptimize(a.data());
  }
}

}  // namespace

BENCHMARK(BM_Td3Update)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Td3TrainingStep)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_Td3ActDeterministic)->Unit(benchmark::kNanosecond);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  add_context();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
