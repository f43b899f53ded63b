// The tilted rays (EnvConfig::tilted_rays, docs/safety.md "A sensor for the
// blind spot"): off by default and then nothing changes; their readings agree
// with ray marching, an independent way to find the first surface; with them
// the policy observation is 24 values whose first 16 are the contract's, the
// state round-trips, the learning interface sizes its space from them, and
// the shield brakes for a steep approach the horizontal rays cannot see.
#include <aerograd/env/drone_env.hpp>
#include <aerograd/env/drone_gym.hpp>
#include <aerograd/env/shield.hpp>
#include <aerograd/env/vec_env.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

namespace ag::env {
namespace {

// The distance along d to the first point inside a sphere or outside the
// arena, by marching in 2e-5 m steps (the readings' own cap at 3 m).
double marched(const Vec3& pos, const Vec3& d, const std::vector<Vec3>& obstacles, double radius) {
  constexpr double step = 2e-5;
  for (double t = 0; t < kRayRange; t += step) {
    const Vec3 p = pos + t * d;
    if ((p.array().abs() > kArenaHalf).any()) return t;
    for (const Vec3& c : obstacles)
      if ((p - c).norm() <= radius) return t;
  }
  return kRayRange;
}

TEST(TiltedRays, DirectionsAreUnitAt45DegreesAboveAndBelow) {
  for (int k = 0; k < kNumTiltedRays; ++k) {
    const Vec3& d = tilted_ray_direction(k);
    EXPECT_NEAR(d.norm(), 1.0, 1e-15) << k;
    EXPECT_NEAR(std::asin(d.z()) * 180 / M_PI, k < 4 ? 45.0 : -45.0, 1e-9) << k;
  }
  // Towards +x, +y, -x, -y in each ring.
  EXPECT_GT(tilted_ray_direction(0).x(), 0);
  EXPECT_GT(tilted_ray_direction(1).y(), 0);
  EXPECT_LT(tilted_ray_direction(6).x(), 0);
  EXPECT_LT(tilted_ray_direction(7).y(), 0);
  EXPECT_THROW(tilted_ray_direction(8), std::invalid_argument);
}

TEST(TiltedRays, ReadingsAgreeWithRayMarching) {
  Rng rng(77);
  int obstacle_hits = 0, wall_hits = 0;
  for (int trial = 0; trial < 60; ++trial) {
    std::vector<Vec3> obstacles;
    for (int i = 0; i < 16; ++i) obstacles.emplace_back(rng.uniform(-4, 4), rng.uniform(-4, 4), rng.uniform(-4, 4));
    Vec3 pos;
    bool inside = true;
    while (inside) {
      pos = Vec3(rng.uniform(-4.9, 4.9), rng.uniform(-4.9, 4.9), rng.uniform(-4.9, 4.9));
      inside = false;
      for (const Vec3& c : obstacles) inside = inside || (pos - c).norm() <= 0.6;
    }
    double out[kNumTiltedRays];
    tilted_ray_readings(pos, obstacles, 0.6, out);
    for (int k = 0; k < kNumTiltedRays; ++k) {
      const double want = marched(pos, tilted_ray_direction(k), obstacles, 0.6);
      EXPECT_NEAR(out[k], want, 3e-5) << "trial " << trial << " ray " << k;
      if (want < kRayRange) {
        const Vec3 p = pos + want * tilted_ray_direction(k);
        ((p.array().abs() > kArenaHalf - 1e-4).any() ? wall_hits : obstacle_hits) += 1;
      }
    }
  }
  EXPECT_GT(obstacle_hits, 10);  // both kinds of surface were met
  EXPECT_GT(wall_hits, 20);
}

TEST(TiltedRays, InsideASphereEveryReadingIsZero) {
  double out[kNumTiltedRays];
  tilted_ray_readings(Vec3(0.1, 0, 0), {Vec3(0, 0, 0)}, 0.6, out);
  for (double r : out) EXPECT_EQ(r, 0.0);
}

TEST(TiltedRays, OffByDefaultThePolicyObservationIsTheContracts) {
  EXPECT_FALSE(EnvConfig{}.tilted_rays);
  EXPECT_EQ(EnvConfig{}.observation_size(), kObsDim);
  DroneEnv env(EnvConfig{}, 3);
  env.reset();
  ASSERT_EQ(env.policy_observation().size(), kObsDim);
  EXPECT_TRUE(env.policy_observation() == Eigen::VectorXd(env.observation()));
  EXPECT_EQ(DroneGymEnv(EnvConfig{}, 3, DroneGymEnv::Actions::continuous).observation_space().shape().at(0), kObsDim);
}

TEST(TiltedRays, OnTheFirst16AreTheContractsAndTheRestTheReadings) {
  EnvConfig tilted;
  tilted.tilted_rays = true;
  DroneEnv with(tilted, 9), without(EnvConfig{}, 9);
  with.reset();
  without.reset();
  Rng rng(4);
  int changing = 0;
  Eigen::VectorXd previous = with.policy_observation().tail<kNumTiltedRays>();
  for (int t = 0; t < 300 && !with.episode_over(); ++t) {
    const Vec3 u(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    const StepResult a = with.step(u), b = without.step(u);
    ASSERT_TRUE(a.obs == b.obs) << t;  // same flight, same 16 values
    ASSERT_EQ(a.reward, b.reward) << t;
    const Eigen::VectorXd& o = with.policy_observation();
    ASSERT_EQ(o.size(), kTiltedObsDim);
    ASSERT_TRUE(o.head<kObsDim>() == a.obs);
    double readings[kNumTiltedRays];
    tilted_ray_readings(with.position(), with.layout().obstacles, with.obstacle_radius(), readings);
    for (int k = 0; k < kNumTiltedRays; ++k) ASSERT_EQ(o(kObsDim + k), readings[k] / kRayRange) << t << " " << k;
    changing += o.tail<kNumTiltedRays>() != previous;
    previous = o.tail<kNumTiltedRays>();
  }
  EXPECT_GT(changing, 10);
}

TEST(TiltedRays, TheStateRoundTripsWithNoise) {
  EnvConfig tilted;
  tilted.tilted_rays = true;
  tilted.sensor_noise = 0.05;
  DroneEnv a(tilted, 21);
  a.reset();
  Rng rng(8);
  for (int t = 0; t < 30; ++t) a.step(Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1)));
  DroneEnv b(tilted, 999);
  b.set_state(a.state());
  ASSERT_TRUE(b.policy_observation() == a.policy_observation());
  for (int t = 0; t < 50 && !a.episode_over(); ++t) {
    const Vec3 u(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    a.step(u);
    b.step(u);
    ASSERT_TRUE(b.policy_observation() == a.policy_observation()) << t;
  }
}

TEST(TiltedRays, TheLearningInterfaceObserves24Values) {
  EnvConfig tilted;
  tilted.tilted_rays = true;
  DroneGymEnv gym_env(tilted, 5, DroneGymEnv::Actions::continuous);
  EXPECT_EQ(gym_env.observation_space().shape().at(0), kTiltedObsDim);
  EXPECT_EQ(DroneGymEnv::observation_box(tilted).shape().at(0), kTiltedObsDim);
  const gym::Observation o = gym_env.reset();
  ASSERT_EQ(o.size(), kTiltedObsDim);
  EXPECT_TRUE(o == gym_env.drone().policy_observation());
  const gym::Step s = gym_env.step(gym::Action{Vec3(0.2, 0.1, -0.3), -1});
  EXPECT_EQ(s.obs.size(), kTiltedObsDim);
  EXPECT_TRUE((s.obs.array().abs() <= 1.0).all());
}

TEST(TiltedRays, VecEnvRefusesThemNamingTheField) {
  EnvConfig tilted;
  tilted.tilted_rays = true;
  try {
    VecEnv v(2, tilted, 1);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("tilted_rays"), std::string::npos) << e.what();
  }
}

// A drone climbing at 45° towards a sphere above and ahead of it: the
// horizontal rays never cross the sphere's slice until the last moment, the
// +45° ray along +x reads it from afar. The paper's sensors leave the shield
// blind and the drone crashes; with the tilted rays it holds off.
TEST(TiltedRays, TheShieldBrakesForASteepApproachOnlyWithThem) {
  Layout arena;
  arena.start = Vec3(-2, 0, -2);
  arena.goal = Vec3(4, 4, -4);
  arena.obstacles = {Vec3(0.5, 0, 0.5)};
  for (bool with_tilted : {false, true}) {
    EnvConfig config;
    config.tilted_rays = with_tilted;
    DroneEnv env(config, 0);
    env.reset_to(arena);
    StepResult r;
    double nearest = 1e9;
    do {
      const Vec3 climb(1, 0, 1);  // full thrust along the +45° diagonal, at the obstacle
      r = env.step(shield_action(env, climb));
      nearest = std::min(nearest, (env.position() - arena.obstacles[0]).norm());
    } while (!r.terminated && !r.truncated);
    if (!with_tilted) {
      EXPECT_TRUE(r.info.crash);
    } else {
      EXPECT_FALSE(r.info.crash);
      EXPECT_GT(nearest, 0.6);
    }
  }
}

TEST(TiltedRays, TheShieldWithThemNeverMakesASafeActionUnsafe) {
  Rng rng(31);
  int safe = 0, unsafe = 0;
  for (int i = 0; i < 10000; ++i) {
    Observation obs = Observation::Zero();
    Vec3 v(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    v *= rng.uniform(0.0, 3.0) / std::max(v.norm(), 1e-9);
    obs.segment<3>(3) = v / kMaxSpeed;
    for (int k = 0; k < kNumRays; ++k) obs(8 + k) = rng.uniform(0.0, 1.0);
    TiltedReadings tilted;
    for (int k = 0; k < kNumTiltedRays; ++k) tilted(k) = rng.uniform(0.0, 1.0);
    const double z = rng.uniform(-5.0, 5.0);
    const Vec3 u(rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2), rng.uniform(-1.2, 1.2));
    const ShieldEnvelope envelope = shield_envelope(obs, z, {}, &tilted);
    ASSERT_EQ(envelope.count, kMaxShieldDirections);
    const Vec3 shielded = shield_action(obs, z, u, {}, &tilted);
    const double before = envelope.violation(u);
    if (before <= 0) {
      ++safe;
      EXPECT_TRUE(shielded == u) << i;
    } else {
      ++unsafe;
      EXPECT_LE(envelope.violation(shielded), before) << i;
    }
    // The paper's ten half-spaces are among the eighteen: an action the wider
    // envelope accepts, the paper's accepts too.
    if (envelope.violation(shielded) <= 0) EXPECT_LE(shield_envelope(obs, z).violation(shielded), 1e-12) << i;
  }
  EXPECT_GT(safe, 500);
  EXPECT_GT(unsafe, 500);
}

}  // namespace
}  // namespace ag::env
