// SAC at the paper's sizes (actor 16-128-128-6, critics 19-128-128-1),
// float, batch 64:
// - BM_SacUpdate: one update (critic step, actor step, Polyak), with the
//   floor measured in the same loop: the matrix products the tape performs
//   for that update, replayed back to back with plain Eigen into
//   preallocated outputs. Counters: floor_us and tape_over_floor, both from
//   the thread's CPU time (the reported time of BM_SacUpdate is that too).
// - BM_SacTrainingStep: whole training steps (action, environment step with
//   8 obstacles, buffer, update) per second.
// - BM_SacActDeterministic: one-observation actor inference.
// The context lists the true parameter counts of every network.
#include <benchmark/benchmark.h>

#include <aerograd/rl/sac.hpp>
#include <support/rl_bench.hpp>

#include <string>
#include <vector>

namespace {
using ag::Mat;
using MatF = Mat<float>;

constexpr int kB = 64, kObs = 16, kAct = 3, kH = 128;

MatF rand_mat(ag::Rng& rng, int r, int c) {
  MatF m(r, c);
  for (Eigen::Index i = 0; i < m.size(); ++i) m(i) = static_cast<float>(rng.normal(0, 0.1));
  return m;
}

// The tape's products for one SAC update, in its order and shapes:
// critic step 25 (target: actor 3 + two target critics 6; critics forward 6;
// critics backward 5 each: 3 weight gradients, 2 input gradients - the first
// layer's input is data), actor step 20 (actor 3; frozen critics forward 6 and
// input gradients 3 each, no weight gradients; actor backward 5). 45 in all;
// ANCHORS.md's 51 also computes critic weight gradients in the actor step.
struct Floor {
  static constexpr int kProducts = 45;
  // weights
  MatF aw1, aw2, aw3, cw1, cw2, cw3;
  // activations and gradients
  MatF s, sa, h1, h2, out6, q, g1, gq, gh, gx19, g6, gw1a, gw2, gw3a, gw1c, gw3c;

  explicit Floor(ag::Rng& rng)
      : aw1(rand_mat(rng, kObs, kH)), aw2(rand_mat(rng, kH, kH)), aw3(rand_mat(rng, kH, 2 * kAct)),
        cw1(rand_mat(rng, kObs + kAct, kH)), cw2(rand_mat(rng, kH, kH)), cw3(rand_mat(rng, kH, 1)),
        s(rand_mat(rng, kB, kObs)), sa(rand_mat(rng, kB, kObs + kAct)), h1(kB, kH), h2(kB, kH), out6(kB, 2 * kAct),
        q(kB, 1), g1(rand_mat(rng, kB, 1)), gq(kB, 1), gh(rand_mat(rng, kB, kH)), gx19(kB, kObs + kAct),
        g6(rand_mat(rng, kB, 2 * kAct)), gw1a(kObs, kH), gw2(kH, kH), gw3a(kH, 2 * kAct), gw1c(kObs + kAct, kH),
        gw3c(kH, 1) {}

  void actor_forward() {
    h1.noalias() = s * aw1;
    h2.noalias() = h1 * aw2;
    out6.noalias() = h2 * aw3;
  }
  void critic_forward() {
    h1.noalias() = sa * cw1;
    h2.noalias() = h1 * cw2;
    q.noalias() = h2 * cw3;
  }
  void critic_backward_weights() {  // 5 products
    gw3c.noalias() = h2.transpose() * g1;
    gh.noalias() = g1 * cw3.transpose();
    gw2.noalias() = h1.transpose() * gh;
    h1.noalias() = gh * cw2.transpose();
    gw1c.noalias() = sa.transpose() * h1;
  }
  void critic_backward_input() {  // 3 products
    gh.noalias() = g1 * cw3.transpose();
    h1.noalias() = gh * cw2.transpose();
    gx19.noalias() = h1 * cw1.transpose();
  }
  void actor_backward() {  // 5 products
    gw3a.noalias() = h2.transpose() * g6;
    gh.noalias() = g6 * aw3.transpose();
    gw2.noalias() = h1.transpose() * gh;
    h1.noalias() = gh * aw2.transpose();
    gw1a.noalias() = s.transpose() * h1;
  }
  void run() {
    // critic step
    actor_forward();
    critic_forward();
    critic_forward();
    critic_forward();
    critic_forward();
    critic_backward_weights();
    critic_backward_weights();
    // actor step
    actor_forward();
    critic_forward();
    critic_forward();
    critic_backward_input();
    critic_backward_input();
    actor_backward();
    benchmark::DoNotOptimize(gw1a.data());
    benchmark::DoNotOptimize(gw1c.data());
    benchmark::ClobberMemory();
  }
};

void add_context() {
  benchmark::AddCustomContext("aerograd_native", AEROGRAD_NATIVE_BUILD ? "yes" : "no");
  ag::rl::SacAgent agent(ag::rl::SacConfig::paper(), 0);
  const long actor = agent.actor().num_parameters(), critic = agent.q1().num_parameters();
  benchmark::AddCustomContext("params_sac_actor_16_128_128_6", std::to_string(actor));
  benchmark::AddCustomContext("params_sac_critic_19_128_128_1", std::to_string(critic));
  benchmark::AddCustomContext("params_sac_trainable_actor_plus_2_critics", std::to_string(actor + 2 * critic));
  benchmark::AddCustomContext("params_sac_with_2_target_critics", std::to_string(actor + 4 * critic));
}

void BM_SacUpdate(benchmark::State& state) {
  ag::rl::SacAgent agent(ag::rl::SacConfig::paper(), 1);
  ag::bench::fill_buffer(agent.buffer(), 5000);
  ag::Rng rng(3);
  Floor floor(rng);
  for (int k = 0; k < 20; ++k) {
    agent.update();
    floor.run();
  }
  ag::bench::tape_vs_floor(
      state, [&] { agent.update(); }, [&] { floor.run(); }, /*manual_time=*/true);
  state.counters["floor_products"] = Floor::kProducts;
}

void BM_SacFloorProducts(benchmark::State& state) {
  ag::Rng rng(3);
  Floor floor(rng);
  for (auto _ : state) floor.run();
}

void BM_SacTrainingStep(benchmark::State& state) {
  ag::bench::training_steps<ag::rl::SacAgent>(state, ag::rl::SacConfig::paper());
}

void BM_SacActDeterministic(benchmark::State& state) {
  ag::bench::act_deterministic<ag::rl::SacAgent>(state, ag::rl::SacConfig::paper());
}

}  // namespace

BENCHMARK(BM_SacUpdate)->UseManualTime()->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SacFloorProducts)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SacTrainingStep)->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_SacActDeterministic)->Unit(benchmark::kNanosecond);

int main(int argc, char** argv) {
  benchmark::Initialize(&argc, argv);
  if (benchmark::ReportUnrecognizedArguments(argc, argv)) return 1;
  add_context();
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
