// aerograd._core: the environment, the vectorised environment, scenarios and
// trained policies for Python (docs/python.md). The Gymnasium-shaped classes
// of the `aerograd` package (aerograd/__init__.py) are thin layers on these.
//
// Bad arguments raise ValueError naming the argument (std::invalid_argument,
// which pybind11 turns into ValueError); values are checked here rather than
// left to pybind11's conversions, which would raise TypeError without a name.
// Every method takes `self` as a handle and checks it (live()): an object
// made with __new__ and no __init__ has storage but no constructed C++ value,
// and raises TypeError instead of reading it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <aerograd/autograd/gemm.hpp>
#include <aerograd/env/drone_env.hpp>
#include <aerograd/env/scenario.hpp>
#include <aerograd/rl/dqn.hpp>

#include <aerograd_version.hpp>
#include <policy_export.hpp>
#include <trained_run.hpp>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <unordered_map>
#include <vector>

namespace py = pybind11;
using namespace ag;

namespace {

[[noreturn]] void bad(const std::string& who, const std::string& field, const std::string& value,
                      const std::string& what) {
  throw std::invalid_argument(who + ": " + field + " = " + value + ": " + what);
}

// The C++ object behind `self`: TypeError when `self` is not a T (a method
// called through the class on another object) or was made with __new__ and
// never initialised (its storage holds no constructed T).
template <class T>
T& live(py::handle self, const char* name) {
  if (!py::isinstance(self, py::type::of<T>()))
    throw py::type_error(std::string(name) + ": self = " + py::repr(self).cast<std::string>() + ": not a " + name);
  auto* inst = reinterpret_cast<py::detail::instance*>(self.ptr());
  const py::detail::value_and_holder vh = inst->get_value_and_holder(py::detail::get_type_info(typeid(T)));
  if (!vh || !vh.holder_constructed())
    throw py::type_error(std::string(name) + ": this object was made with __new__ and never initialised; make it as " +
                         name + "(...)");
  return *vh.template value_ptr<T>();
}

std::string show(py::handle v) {
  std::string s = py::repr(v).cast<std::string>();
  return s.size() > 80 ? s.substr(0, 77) + "..." : s;
}

std::string shape_of(const py::array& a) {
  std::string shape = "shape (";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
  return shape + (a.ndim() == 1 ? ",)" : ")");
}

bool is_integer(py::handle v) {
  return !py::isinstance<py::bool_>(v) && (py::isinstance<py::int_>(v) || py::hasattr(v, "__index__"));
}

std::uint64_t to_seed(py::handle v, const std::string& who, const std::string& field) {
  if (!is_integer(v) || py::isinstance<py::array>(v)) bad(who, field, show(v), "must be an integer in [0, 2**64)");
  const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(v.ptr()));
  if (!i) throw py::error_already_set();
  if (i < py::int_(0) || i > py::int_(std::numeric_limits<std::uint64_t>::max()))
    bad(who, field, show(v), "must be an integer in [0, 2**64)");
  return i.cast<std::uint64_t>();
}

long to_int(py::handle v, const std::string& who, const std::string& field, long lo, long hi) {
  const std::string range = "must be an integer in [" + std::to_string(lo) + ", " +
                            (hi == std::numeric_limits<int>::max() ? std::string("2**31)") : std::to_string(hi) + "]");
  if (!is_integer(v) || py::isinstance<py::array>(v)) bad(who, field, show(v), range);
  const py::int_ i = py::reinterpret_steal<py::int_>(PyNumber_Index(v.ptr()));
  if (!i) throw py::error_already_set();
  if (i < py::int_(lo) || i > py::int_(hi)) bad(who, field, show(v), range);
  return i.cast<long>();
}

double to_number(py::handle v, const std::string& who, const std::string& field) {
  if (py::isinstance<py::bool_>(v) || py::isinstance<py::array>(v) ||
      !(py::isinstance<py::float_>(v) || is_integer(v) || py::hasattr(v, "__float__")))
    bad(who, field, show(v), "must be a number");
  double x = 0;
  try {
    x = v.cast<double>();
  } catch (const py::cast_error&) {
    bad(who, field, show(v), "must be a number");
  } catch (const py::error_already_set&) {
    bad(who, field, show(v), "must be a number");
  }
  if (!std::isfinite(x)) bad(who, field, show(v), "must be finite");
  return x;
}

bool to_bool(py::handle v, const std::string& who, const std::string& field) {
  if (!py::isinstance<py::bool_>(v)) bad(who, field, show(v), "must be True or False");
  return v.cast<bool>();
}

// A float64 C-contiguous array of real numbers from any array-like, or a
// ValueError naming `field`: bool, complex, string and object arrays are
// refused (numpy would turn True into 1.0 and drop an imaginary part).
py::array_t<double, py::array::c_style | py::array::forcecast> to_real_array(py::handle v, const std::string& who,
                                                                             const std::string& field,
                                                                             const std::string& what) {
  py::array raw;
  try {
    raw = py::array::ensure(v);
  } catch (const py::error_already_set&) {
  }
  if (!raw) bad(who, field, show(v), what);
  const char kind = raw.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    bad(who, field, show(v), what + " (got an array of dtype " + py::str(raw.dtype()).cast<std::string>() + ")");
  auto a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
  if (!a) bad(who, field, show(v), what);
  return a;
}

// The environment's keyword arguments, checked with their Python names.
env::EnvConfig make_config(const std::string& who, py::handle obstacles, py::handle reward_mode, py::handle noise,
                           py::handle wind, py::handle max_steps, py::handle obstacle_radius,
                           py::handle obstacle_speed, py::handle domain_randomisation,
                           py::handle tilted_rays = py::bool_(false)) {
  env::EnvConfig c;
  c.n_obstacles = static_cast<int>(to_int(obstacles, who, "obstacles", 0, 64));
  if (!py::isinstance<py::str>(reward_mode))
    bad(who, "reward_mode", show(reward_mode), "must be one of 'full', 'no_energy', 'no_bat_scale', 'standard'");
  try {
    c.reward_mode = env::parse_reward_mode(reward_mode.cast<std::string>());
  } catch (const std::invalid_argument&) {
    bad(who, "reward_mode", show(reward_mode), "must be one of 'full', 'no_energy', 'no_bat_scale', 'standard'");
  }
  c.sensor_noise = to_number(noise, who, "noise");
  if (c.sensor_noise < 0) bad(who, "noise", show(noise), "must be >= 0");
  c.wind_sigma = to_number(wind, who, "wind");
  if (c.wind_sigma < 0) bad(who, "wind", show(wind), "must be >= 0");
  c.max_steps = static_cast<int>(to_int(max_steps, who, "max_steps", 1, std::numeric_limits<int>::max()));
  c.obstacle_radius = to_number(obstacle_radius, who, "obstacle_radius");
  if (!(c.obstacle_radius > 0 && c.obstacle_radius <= 1.5))
    bad(who, "obstacle_radius", show(obstacle_radius), "must be in (0, 1.5]");
  c.obstacle_speed = to_number(obstacle_speed, who, "obstacle_speed");
  if (c.obstacle_speed < 0) bad(who, "obstacle_speed", show(obstacle_speed), "must be >= 0");
  c.domain_randomisation = to_bool(domain_randomisation, who, "domain_randomisation");
  c.tilted_rays = to_bool(tilted_rays, who, "tilted_rays");
  c.validate();
  return c;
}

env::EnvConfig config_from_kwargs(const std::string& who, const py::dict& d) {
  auto get = [&](const char* key) -> py::object {
    if (!d.contains(key)) bad(who, "config", show(d), std::string("lacks '") + key + "'");
    return d[key];
  };
  // tilted_rays is optional: a config of the paper's sensors leaves it out.
  const py::object tilted = d.contains("tilted_rays") ? py::object(d["tilted_rays"]) : py::object(py::bool_(false));
  return make_config(who, get("obstacles"), get("reward_mode"), get("noise"), get("wind"), get("max_steps"),
                     get("obstacle_radius"), get("obstacle_speed"), get("domain_randomisation"), tilted);
}

// The DroneEnv keyword arguments that rebuild this config.
py::dict config_kwargs(const env::EnvConfig& c) {
  py::dict d;
  d["obstacles"] = c.n_obstacles;
  d["reward_mode"] = std::string(env::to_string(c.reward_mode));
  d["noise"] = c.sensor_noise;
  d["wind"] = c.wind_sigma;
  d["max_steps"] = c.max_steps;
  d["obstacle_radius"] = c.obstacle_radius;
  d["obstacle_speed"] = c.obstacle_speed;
  d["domain_randomisation"] = c.domain_randomisation;
  if (c.tilted_rays) d["tilted_rays"] = true;  // only when on: the paper's sensors' dicts stay as they were
  return d;
}

py::array_t<double> vec_array(const env::Vec3& v) {
  py::array_t<double> a(3);
  for (int i = 0; i < 3; ++i) a.mutable_at(i) = v(i);
  return a;
}

// What the policy observes: the contract's 16 values, or 24 with the tilted rays.
py::array_t<double> obs_array(const Eigen::VectorXd& o) {
  py::array_t<double> a(o.size());
  for (Eigen::Index i = 0; i < o.size(); ++i) a.mutable_at(i) = o(i);
  return a;
}

py::array_t<double> points_array(const std::vector<env::Vec3>& points) {
  py::array_t<double> a({static_cast<py::ssize_t>(points.size()), static_cast<py::ssize_t>(3)});
  auto m = a.mutable_unchecked<2>();
  for (std::size_t k = 0; k < points.size(); ++k)
    for (int i = 0; i < 3; ++i) m(static_cast<py::ssize_t>(k), i) = points[k](i);
  return a;
}

// A (3,) array of finite numbers from any array-like.
env::Vec3 to_vec3(py::handle v, const std::string& who, const std::string& field) {
  const auto a = to_real_array(v, who, field, "must be 3 numbers");
  if (a.ndim() != 1 || a.shape(0) != 3) bad(who, field, show(v), "must be 3 numbers");
  const env::Vec3 x(a.at(0), a.at(1), a.at(2));
  if (!x.allFinite()) bad(who, field, show(v), "must be finite");
  return x;
}

// An (m, 3) array (m may be 0) from any array-like.
std::vector<env::Vec3> to_points(py::handle v, const std::string& who, const std::string& field) {
  if (v.is_none()) return {};
  const auto a = to_real_array(v, who, field, "must be an (m, 3) array of numbers");
  if (a.ndim() == 1 && a.shape(0) == 0) return {};
  if (a.ndim() != 2 || a.shape(1) != 3) bad(who, field, show(v), "must be an (m, 3) array of numbers");
  if (a.shape(0) > 64) bad(who, field, "an array of " + shape_of(a), "must have at most 64 rows (obstacles)");
  std::vector<env::Vec3> points;
  for (py::ssize_t k = 0; k < a.shape(0); ++k) {
    const env::Vec3 p(a.at(k, 0), a.at(k, 1), a.at(k, 2));
    if (!p.allFinite()) bad(who, field + "[" + std::to_string(k) + "]", show(v), "must be finite");
    points.push_back(p);
  }
  return points;
}

std::vector<py::object> points_list(const std::vector<env::Vec3>& points) {
  std::vector<py::object> rows;
  for (const auto& p : points) rows.push_back(py::make_tuple(p.x(), p.y(), p.z()));
  return rows;
}

py::dict reward_terms(const env::RewardTerms& t) {
  py::dict d;
  d["step"] = t.step;
  d["progress"] = t.progress;
  d["energy"] = t.energy;
  d["terminal"] = t.terminal;
  return d;
}

// What ended the episode: a crash wins over out of bounds when one step is
// both (the -100 is paid once), as the environment decides.
py::object termination(const env::StepInfo& info, bool truncated) {
  if (info.crash) return py::str("crash");
  if (info.out_of_bounds) return py::str("out_of_bounds");
  if (info.success) return py::str("success");
  if (info.depleted) return py::str("depleted");
  if (truncated) return py::str("truncated");
  return py::none();
}

py::dict info_dict(const env::StepInfo& info, bool truncated) {
  py::dict d;
  d["termination"] = termination(info, truncated);
  d["success"] = info.success;
  d["crash"] = info.crash;
  d["out_of_bounds"] = info.out_of_bounds;
  d["depleted"] = info.depleted;
  d["battery_used"] = info.battery_used;
  d["goal_distance"] = info.goal_distance;
  d["battery_drain"] = info.battery_drain;
  d["step"] = info.step;
  d["reward_terms"] = reward_terms(info.terms);
  d["cost"] = info.cost;
  return d;
}

env::Layout make_layout(py::handle obstacles, py::handle start, py::handle goal, py::handle velocities) {
  env::Layout l;
  l.obstacles = to_points(obstacles, "Layout", "obstacles");
  l.obstacle_velocities = to_points(velocities, "Layout", "obstacle_velocities");
  l.start = to_vec3(start, "Layout", "start");
  l.goal = to_vec3(goal, "Layout", "goal");
  if (!l.obstacle_velocities.empty() && l.obstacle_velocities.size() != l.obstacles.size())
    bad("Layout", "obstacle_velocities", std::to_string(l.obstacle_velocities.size()) + " rows",
        "must be none or one per obstacle (" + std::to_string(l.obstacles.size()) + ")");
  return l;
}

py::tuple layout_state(const env::Layout& l) {
  return py::make_tuple(points_list(l.obstacles), py::make_tuple(l.start.x(), l.start.y(), l.start.z()),
                        py::make_tuple(l.goal.x(), l.goal.y(), l.goal.z()), points_list(l.obstacle_velocities));
}

env::Layout layout_from_state(py::handle state) {
  if (!py::isinstance<py::tuple>(state) || py::len(state) != 4)
    bad("Layout.__setstate__", "state", show(state), "must be a tuple (obstacles, start, goal, obstacle_velocities)");
  const py::tuple t = py::reinterpret_borrow<py::tuple>(state);
  return make_layout(t[0], t[1], t[2], t[3]);
}

const char* mode_name(int m) { return m == 0 ? "NextStep" : m == 1 ? "SameStep" : "Disabled"; }

// ------------------------------------------------------------------ DroneEnv

class PyDroneEnv {
 public:
  PyDroneEnv(py::handle seed, py::handle obstacles, py::handle reward_mode, py::handle noise, py::handle wind,
             py::handle max_steps, py::handle obstacle_radius, py::handle obstacle_speed,
             py::handle domain_randomisation, py::handle tilted_rays)
      : env_(make_config("DroneEnv", obstacles, reward_mode, noise, wind, max_steps, obstacle_radius, obstacle_speed,
                         domain_randomisation, tilted_rays),
             to_seed(seed, "DroneEnv", "seed")) {}
  PyDroneEnv(const env::EnvConfig& config, std::uint64_t seed) : env_(config, seed) {}

  py::tuple reset(py::handle seed) {
    std::optional<std::uint64_t> s;
    if (!seed.is_none()) s = to_seed(seed, "DroneEnv.reset", "seed");
    const env::ResetResult r = env_.reset(s);
    return py::make_tuple(obs_array(env_.policy_observation()), info_dict(r.info, false));
  }

  py::tuple reset_to(py::handle layout) {
    if (!py::isinstance<env::Layout>(layout))
      bad("DroneEnv.reset_to", "layout", show(layout), "must be an aerograd.Layout");
    const env::ResetResult r = env_.reset_to(live<env::Layout>(layout, "Layout"));
    return py::make_tuple(obs_array(env_.policy_observation()), info_dict(r.info, false));
  }

  py::tuple step(py::handle action) {
    const std::string what = "must be 3 numbers (u in [-1, 1]^3; outside is clipped)";
    const auto a = to_real_array(action, "DroneEnv.step", "action", what);
    if (a.ndim() != 1 || a.shape(0) != env::kActDim) bad("DroneEnv.step", "action", show(action), what);
    const env::StepResult r = env_.step(env::Vec3(a.at(0), a.at(1), a.at(2)));
    return py::make_tuple(obs_array(env_.policy_observation()), r.reward, r.terminated, r.truncated,
                          info_dict(r.info, r.truncated));
  }

  // Everything the environment is between two steps, as plain Python values
  // (pickle): the config, the seed and DroneEnv::State.
  py::tuple get_state() const {
    const env::DroneEnv::State s = env_.state();
    auto v3 = [](const env::Vec3& v) { return py::make_tuple(v.x(), v.y(), v.z()); };
    std::vector<double> obs(s.observation.data(), s.observation.data() + env::kObsDim);
    std::vector<std::uint64_t> rngs(s.layout_rng.begin(), s.layout_rng.end());
    rngs.insert(rngs.end(), s.step_rng.begin(), s.step_rng.end());
    py::tuple t = py::make_tuple(config_kwargs(env_.config()), env_.seed(), layout_state(s.layout),
                                 layout_state(s.initial_layout), v3(s.position), v3(s.velocity), s.battery, s.steps,
                                 s.over, s.obstacle_radius, s.drag, s.mass_scale, obs, rngs);
    if (!env_.config().tilted_rays) return t;
    // With the tilted rays a 15th value: their normalised readings.
    std::vector<double> tilted(s.tilted_observation.data(), s.tilted_observation.data() + env::kNumTiltedRays);
    return py::tuple(t + py::make_tuple(tilted));
  }

  static PyDroneEnv from_state(py::handle state) {
    const std::string who = "DroneEnv.__setstate__";
    if (!py::isinstance<py::tuple>(state) || (py::len(state) != 14 && py::len(state) != 15))
      bad(who, "state", show(state), "must be 14 values (15 with the tilted rays)");
    const py::tuple t = py::reinterpret_borrow<py::tuple>(state);
    if (!py::isinstance<py::dict>(t[0])) bad(who, "config", show(t[0]), "must be a dict");
    PyDroneEnv e(config_from_kwargs(who, py::reinterpret_borrow<py::dict>(t[0])), to_seed(t[1], who, "seed"));
    if ((py::len(t) == 15) != e.env_.config().tilted_rays)
      bad(who, "state", show(state), "must be 15 values with tilted_rays, 14 without");
    env::DroneEnv::State s;
    s.layout = layout_from_state(t[2]);
    s.initial_layout = layout_from_state(t[3]);
    s.position = to_vec3(t[4], who, "position");
    s.velocity = to_vec3(t[5], who, "velocity");
    s.battery = to_number(t[6], who, "battery");
    s.steps = static_cast<int>(to_int(t[7], who, "steps", 0, std::numeric_limits<int>::max()));
    s.over = to_bool(t[8], who, "over");
    s.obstacle_radius = to_number(t[9], who, "obstacle_radius");
    s.drag = to_number(t[10], who, "drag");
    s.mass_scale = to_number(t[11], who, "mass_scale");
    const auto obs = to_real_array(t[12], who, "observation", "must be 16 numbers");
    if (obs.ndim() != 1 || obs.shape(0) != env::kObsDim) bad(who, "observation", show(t[12]), "must be 16 numbers");
    for (int j = 0; j < env::kObsDim; ++j) s.observation(j) = obs.at(j);
    if (!py::isinstance<py::sequence>(t[13]) || py::len(t[13]) != 8) bad(who, "rngs", show(t[13]), "must be 8 words");
    const py::sequence words = py::reinterpret_borrow<py::sequence>(t[13]);
    for (int k = 0; k < 4; ++k) s.layout_rng[static_cast<std::size_t>(k)] = to_seed(words[k], who, "rngs");
    for (int k = 0; k < 4; ++k) s.step_rng[static_cast<std::size_t>(k)] = to_seed(words[4 + k], who, "rngs");
    if (py::len(t) == 15) {
      const auto tilted = to_real_array(t[14], who, "tilted readings", "must be 8 numbers");
      if (tilted.ndim() != 1 || tilted.shape(0) != env::kNumTiltedRays)
        bad(who, "tilted readings", show(t[14]), "must be 8 numbers");
      for (int j = 0; j < env::kNumTiltedRays; ++j) s.tilted_observation(j) = tilted.at(j);
    }
    e.env_.set_state(s);
    return e;
  }

  const env::DroneEnv& env() const { return env_; }

 private:
  env::DroneEnv env_;
};

// ------------------------------------------------------------------- VecEnv

// n copies of DroneEnv (copy i seeded seed + i) stepped without the GIL, with
// Gymnasium 1.x's vector API: autoreset on the next step (the default), on
// the same step (final_obs / final_info), or never (reset with a mask). The
// results are written into arrays allocated once; step() returns copies of
// them (copy=True, Gymnasium's default) or the arrays themselves (copy=False:
// the same tuple every time, overwritten by the next step).
class PyVecEnv {
 public:
  enum Mode { next_step = 0, same_step = 1, disabled = 2 };
  static constexpr long kMaxCopies = 1 << 16;

  // The info keys: the fields of StepInfo, the reward terms flattened.
  static constexpr const char* kInfoKeys[] = {"success",      "crash",         "out_of_bounds", "depleted",
                                              "battery_used", "goal_distance", "battery_drain", "step",
                                              "r_step",       "r_progress",    "r_energy",      "r_terminal",
                                              "cost"};

  PyVecEnv(py::handle n, py::handle seed, py::handle obstacles, py::handle reward_mode, py::handle noise,
           py::handle wind, py::handle max_steps, py::handle obstacle_radius, py::handle obstacle_speed,
           py::handle domain_randomisation, py::handle autoreset_mode, py::handle copy)
      : n_(static_cast<int>(to_int(n, "VecEnv", "n", 1, kMaxCopies))) {
    const env::EnvConfig config = make_config("VecEnv", obstacles, reward_mode, noise, wind, max_steps,
                                              obstacle_radius, obstacle_speed, domain_randomisation);  // no tilted rays
    const std::uint64_t s = to_seed(seed, "VecEnv", "seed");
    mode_ = parse_mode(autoreset_mode);
    copy_ = to_bool(copy, "VecEnv", "copy");
    envs_.reserve(static_cast<std::size_t>(n_));
    for (int i = 0; i < n_; ++i) envs_.emplace_back(config, s + static_cast<std::uint64_t>(i));
    pending_.assign(static_cast<std::size_t>(n_), 0);
    const std::vector<py::ssize_t> rows{n_, env::kObsDim};
    obs_ = py::array_t<double>(rows);
    final_obs_ = py::array_t<double>(rows);
    rewards_ = py::array_t<double>(n_);
    terminated_ = py::array_t<bool>(n_);
    truncated_ = py::array_t<bool>(n_);
    final_mask_ = py::array_t<bool>(n_);
    reset_mask_ = py::array_t<bool>(n_);
    all_ = py::array_t<bool>(n_);
    final_objects_ = py::array(py::dtype("O"), std::vector<py::ssize_t>{n_});
    for (auto* fields : {&info_, &final_info_}) {
      fields->bools.clear();
      for (int k = 0; k < 4; ++k) fields->bools.emplace_back(n_);
      fields->reals.clear();
      for (int k = 0; k < 8; ++k) fields->reals.emplace_back(n_);
      fields->steps = py::array_t<std::int32_t>(n_);
    }
    for (py::array* a : all_arrays()) std::fill_n(static_cast<char*>(a->mutable_data()), a->nbytes(), 0);
    std::fill_n(all_.mutable_data(), n_, true);
    for (int i = 0; i < n_; ++i) {
      row_views_.push_back(obs_row(final_obs_, i));
      set_object(i, py::none());
    }
    // The dicts and tuples handed out (copy=False), made once.
    info_dict_ = fields_dict(info_, all_);
    reset_info_dict_ = fields_dict(info_, reset_mask_);
    final_info_dict_ = fields_dict(final_info_, final_mask_);
    info_final_dict_ = fields_dict(info_, all_);
    info_final_dict_["final_obs"] = final_objects_;
    info_final_dict_["_final_obs"] = final_mask_;
    info_final_dict_["final_info"] = final_info_dict_;
    info_final_dict_["_final_info"] = final_mask_;
    result_ = py::make_tuple(obs_, rewards_, terminated_, truncated_, info_dict_);
    result_final_ = py::make_tuple(obs_, rewards_, terminated_, truncated_, info_final_dict_);
    // Every copy starts its first episode.
    for (int i = 0; i < n_; ++i) write_reset(i, envs_[static_cast<std::size_t>(i)].reset());
  }

  py::tuple reset(py::handle seed, py::handle options) {
    check_open("VecEnv.reset");
    // Per copy: no seed (continue its streams) or one.
    std::vector<std::optional<std::uint64_t>> seeds(static_cast<std::size_t>(n_));
    if (py::isinstance<py::list>(seed) || py::isinstance<py::tuple>(seed)) {
      const py::sequence list = py::reinterpret_borrow<py::sequence>(seed);
      if (static_cast<int>(py::len(list)) != n_)
        bad("VecEnv.reset", "seed", show(seed), "a list of seeds must hold one per copy (" + std::to_string(n_) + ")");
      for (int i = 0; i < n_; ++i)
        if (!list[i].is_none()) seeds[static_cast<std::size_t>(i)] = to_seed(list[i], "VecEnv.reset", "seed[" + std::to_string(i) + "]");
    } else if (!seed.is_none()) {
      const std::uint64_t s = to_seed(seed, "VecEnv.reset", "seed");
      if (s > std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(n_ - 1))
        bad("VecEnv.reset", "seed", show(seed), "must leave room for seed + i of every copy (< 2**64 - n + 1)");
      for (int i = 0; i < n_; ++i) seeds[static_cast<std::size_t>(i)] = s + static_cast<std::uint64_t>(i);
    }
    std::vector<std::uint8_t> mask(static_cast<std::size_t>(n_), 1);
    if (!options.is_none()) {
      if (!py::isinstance<py::dict>(options)) bad("VecEnv.reset", "options", show(options), "must be a dict or None");
      const py::dict d = py::reinterpret_borrow<py::dict>(options);
      for (auto item : d)
        if (item.first.cast<std::string>() != "reset_mask")
          bad("VecEnv.reset", "options key", show(item.first), "unknown (allowed: 'reset_mask')");
      if (d.contains("reset_mask")) {
        const py::object m = d["reset_mask"];
        const std::string what = "must be a numpy bool array of shape (" + std::to_string(n_) +
                                 ",) with at least one True";
        if (!py::isinstance<py::array>(m)) bad("VecEnv.reset", "options['reset_mask']", show(m), what);
        const py::array a = py::reinterpret_borrow<py::array>(m);
        if (a.dtype().kind() != 'b' || a.ndim() != 1 || a.shape(0) != n_)
          bad("VecEnv.reset", "options['reset_mask']", "an array of " + shape_of(a) + " and dtype " +
                                                           py::str(a.dtype()).cast<std::string>(), what);
        const auto b = py::array_t<bool, py::array::forcecast>::ensure(a);
        bool any = false;
        for (int i = 0; i < n_; ++i) any |= (mask[static_cast<std::size_t>(i)] = b.at(i));
        if (!any) bad("VecEnv.reset", "options['reset_mask']", show(m), what);
      }
    }
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      for (int i = 0; i < n_ && !closed_; ++i) {
        const auto k = static_cast<std::size_t>(i);
        reset_mask_.mutable_data()[i] = mask[k];
        if (!mask[k]) continue;
        write_reset(i, envs_[k].reset(seeds[k]));
        rewards_.mutable_data()[i] = 0;
        terminated_.mutable_data()[i] = false;
        truncated_.mutable_data()[i] = false;
        final_mask_.mutable_data()[i] = false;
        pending_[k] = 0;
      }
    }
    check_open("VecEnv.reset");  // closed by another thread meanwhile
    py::tuple out = py::make_tuple(obs_, reset_info_dict_);
    return copy_ ? deep_copy(out).cast<py::tuple>() : out;
  }

  py::tuple step(py::handle actions) {
    check_open("VecEnv.step");
    const std::string what = "must have shape (n, 3) = (" + std::to_string(n_) + ", 3)";
    py::array_t<double, py::array::c_style | py::array::forcecast> a;
    {
      py::array raw;
      try {
        raw = py::array::ensure(actions);
      } catch (const py::error_already_set&) {
      }
      if (!raw) bad("VecEnv.step", "actions", show(actions), what);
      const char kind = raw.dtype().kind();
      if (kind != 'f' && kind != 'i' && kind != 'u')
        bad("VecEnv.step", "actions", "an array of dtype " + py::str(raw.dtype()).cast<std::string>(),
            "must be real numbers");
      if (raw.ndim() != 2 || raw.shape(0) != n_ || raw.shape(1) != env::kActDim)
        bad("VecEnv.step", "actions", "an array of " + shape_of(raw), what);
      a = py::array_t<double, py::array::c_style | py::array::forcecast>::ensure(raw);
    }
    const double* u = a.data();
    for (py::ssize_t k = 0; k < a.size(); ++k)
      if (!std::isfinite(u[k]))
        bad("VecEnv.step", "actions(" + std::to_string(k / env::kActDim) + ", " + std::to_string(k % env::kActDim) + ")",
            std::to_string(u[k]), "must be finite");
    bool any_final = false;
    int ended_copy = -1;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      // Under the lock: another thread may have closed the VecEnv.
      if (!closed_ && mode_ == disabled)
        for (int i = 0; i < n_ && ended_copy < 0; ++i)
          if (envs_[static_cast<std::size_t>(i)].episode_over()) ended_copy = i;
      const int n = closed_ || ended_copy >= 0 ? 0 : n_;
      double* rewards = rewards_.mutable_data();
      bool* terminated = terminated_.mutable_data();
      bool* truncated = truncated_.mutable_data();
      bool* final_mask = final_mask_.mutable_data();
      for (int i = 0; i < n; ++i) {
        const auto k = static_cast<std::size_t>(i);
        env::DroneEnv& e = envs_[k];
        final_mask[i] = false;
        if (mode_ == next_step && pending_[k]) {
          // The episode ended on the previous step: this step starts the next
          // one (its action is not used), reward 0, no flags.
          pending_[k] = 0;
          write_reset(i, e.reset());
          rewards[i] = 0;
          terminated[i] = truncated[i] = false;
          continue;
        }
        const env::StepResult r = e.step(env::Vec3(u[3 * i], u[3 * i + 1], u[3 * i + 2]));
        rewards[i] = r.reward;
        terminated[i] = r.terminated;
        truncated[i] = r.truncated;
        const bool ended = r.terminated || r.truncated;
        if (mode_ == same_step && ended) {
          // The ended episode's last observation and info go to final_obs /
          // final_info; obs and info are the new episode's first.
          write_obs(final_obs_, i, r.obs);
          write_info(final_info_, i, r.info);
          final_mask[i] = true;
          any_final = true;
          write_reset(i, e.reset());
          continue;
        }
        write_obs(obs_, i, r.obs);
        write_info(info_, i, r.info);
        if (mode_ == next_step) pending_[k] = ended;
      }
    }
    check_open("VecEnv.step");
    if (ended_copy >= 0)
      bad("VecEnv.step", "copy " + std::to_string(ended_copy), "an ended episode",
          "autoreset_mode is Disabled: reset it first, reset(options={'reset_mask': mask})");
    if (any_final)
      for (int i = 0; i < n_; ++i)
        set_object(i, final_mask_.data()[i] ? py::object(row_views_[static_cast<std::size_t>(i)]) : py::none());
    const py::tuple& out = any_final ? result_final_ : result_;
    return copy_ ? deep_copy(out).cast<py::tuple>() : out;
  }

  void close() {
    if (closed_) return;
    py::gil_scoped_release release;
    std::lock_guard<std::mutex> lock(mutex_);
    closed_ = true;
    envs_.clear();
    envs_.shrink_to_fit();
  }

  py::object layout(py::handle i) {
    const long k = to_int(i, "VecEnv.layout", "i", 0, n_ - 1);
    env::Layout l;
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      if (!closed_) l = envs_[static_cast<std::size_t>(k)].layout();
    }
    check_open("VecEnv.layout");
    return py::cast(l);
  }

  int size() const { return n_; }
  bool closed() const { return closed_; }
  bool copies() const { return copy_; }
  const char* mode() const { return mode_name(mode_); }
  py::array_t<double> observations() const { return obs_; }

 private:
  struct Fields {
    std::vector<py::array_t<bool>> bools;    // success, crash, out_of_bounds, depleted
    std::vector<py::array_t<double>> reals;  // battery_used, goal_distance, battery_drain, r_step .. r_terminal
    py::array_t<std::int32_t> steps;
  };

  static Mode parse_mode(py::handle m) {
    // AutoresetMode members (gymnasium's or aerograd's) carry their name in .value.
    py::object v = py::reinterpret_borrow<py::object>(m);
    if (!py::isinstance<py::str>(v) && py::hasattr(v, "value")) v = v.attr("value");
    if (py::isinstance<py::str>(v)) {
      const std::string s = v.cast<std::string>();
      if (s == "NextStep" || s == "NEXT_STEP" || s == "next_step") return next_step;
      if (s == "SameStep" || s == "SAME_STEP" || s == "same_step") return same_step;
      if (s == "Disabled" || s == "DISABLED" || s == "disabled") return disabled;
    }
    bad("VecEnv", "autoreset_mode", show(m), "must be AutoresetMode.NEXT_STEP, SAME_STEP or DISABLED "
                                             "(or 'NextStep', 'SameStep', 'Disabled')");
  }

  void check_open(const char* who) const {
    if (closed_) throw std::runtime_error(std::string(who) + ": the VecEnv is closed (close() was called)");
  }

  std::vector<py::array*> all_arrays() {
    std::vector<py::array*> out{&obs_, &final_obs_, &rewards_, &terminated_, &truncated_,
                                &final_mask_, &reset_mask_, &all_};
    for (auto* f : {&info_, &final_info_}) {
      for (auto& a : f->bools) out.push_back(&a);
      for (auto& a : f->reals) out.push_back(&a);
      out.push_back(&f->steps);
    }
    return out;
  }

  static py::array obs_row(py::array_t<double>& a, int i) {
    return a[py::make_tuple(i, py::ellipsis())].cast<py::array>();
  }

  py::dict fields_dict(Fields& f, const py::array_t<bool>& mask) {
    py::dict d;
    auto put = [&](const char* key, const py::array& a) {
      d[key] = a;
      d[(std::string("_") + key).c_str()] = mask;
    };
    for (int k = 0; k < 4; ++k) put(kInfoKeys[k], f.bools[static_cast<std::size_t>(k)]);
    for (int k = 0; k < 3; ++k) put(kInfoKeys[4 + k], f.reals[static_cast<std::size_t>(k)]);
    put(kInfoKeys[7], f.steps);
    for (int k = 3; k < 8; ++k) put(kInfoKeys[5 + k], f.reals[static_cast<std::size_t>(k)]);
    return d;
  }

  void set_object(int i, py::object value) {
    auto** data = static_cast<PyObject**>(final_objects_.mutable_data());
    PyObject* old = data[i];
    data[i] = value.release().ptr();
    Py_XDECREF(old);
  }

  static void write_obs(py::array_t<double>& a, int i, const env::Observation& o) {
    double* row = a.mutable_data() + static_cast<std::ptrdiff_t>(i) * env::kObsDim;
    for (int j = 0; j < env::kObsDim; ++j) row[j] = o(j);
  }

  static void write_info(Fields& f, int i, const env::StepInfo& s) {
    f.bools[0].mutable_data()[i] = s.success;
    f.bools[1].mutable_data()[i] = s.crash;
    f.bools[2].mutable_data()[i] = s.out_of_bounds;
    f.bools[3].mutable_data()[i] = s.depleted;
    f.reals[0].mutable_data()[i] = s.battery_used;
    f.reals[1].mutable_data()[i] = s.goal_distance;
    f.reals[2].mutable_data()[i] = s.battery_drain;
    f.reals[3].mutable_data()[i] = s.terms.step;
    f.reals[4].mutable_data()[i] = s.terms.progress;
    f.reals[5].mutable_data()[i] = s.terms.energy;
    f.reals[6].mutable_data()[i] = s.terms.terminal;
    f.reals[7].mutable_data()[i] = s.cost;
    f.steps.mutable_data()[i] = s.step;
  }

  void write_reset(int i, const env::ResetResult& r) {
    write_obs(obs_, i, r.obs);
    write_info(info_, i, r.info);
  }

  // A copy of a result that shares nothing with the arrays the next step
  // writes (Gymnasium's copy=True). An array that appears several times (the
  // masks) is copied once, so the copy has the original's structure.
  static py::object deep_copy(py::handle v) {
    std::unordered_map<PyObject*, py::object> memo;
    return deep_copy(v, memo);
  }

  static py::object deep_copy(py::handle v, std::unordered_map<PyObject*, py::object>& memo) {
    if (py::isinstance<py::tuple>(v)) {
      const py::tuple t = py::reinterpret_borrow<py::tuple>(v);
      py::tuple out(t.size());
      for (std::size_t k = 0; k < t.size(); ++k) out[k] = deep_copy(t[k], memo);
      return out;
    }
    if (py::isinstance<py::dict>(v)) {
      py::dict out;
      for (auto item : py::reinterpret_borrow<py::dict>(v)) out[item.first] = deep_copy(item.second, memo);
      return out;
    }
    if (!py::isinstance<py::array>(v)) return py::reinterpret_borrow<py::object>(v);
    if (auto seen = memo.find(v.ptr()); seen != memo.end()) return seen->second;
    const py::array a = py::reinterpret_borrow<py::array>(v);
    py::object copy;
    if (a.dtype().kind() != 'O') {
      constexpr int c_order = 0;  // NPY_CORDER
      copy = py::reinterpret_steal<py::object>(py::detail::npy_api::get().PyArray_NewCopy_(a.ptr(), c_order));
      if (!copy) throw py::error_already_set();
    } else {
      py::array out(py::dtype("O"), std::vector<py::ssize_t>{a.shape(0)});
      PyObject* const* src = static_cast<PyObject* const*>(a.data());
      auto** dst = static_cast<PyObject**>(out.mutable_data());
      for (py::ssize_t k = 0; k < a.shape(0); ++k) {
        py::object item = src[k] ? deep_copy(py::handle(src[k]), memo) : py::none();
        PyObject* old = dst[k];
        dst[k] = item.release().ptr();
        Py_XDECREF(old);
      }
      copy = out;
    }
    memo.emplace(v.ptr(), copy);
    return copy;
  }

  int n_;
  Mode mode_ = next_step;
  bool copy_ = true;
  std::atomic<bool> closed_ = false;
  std::vector<env::DroneEnv> envs_;
  std::vector<std::uint8_t> pending_;  // next-step mode: the copy's episode ended on the previous step
  py::array_t<double> obs_, final_obs_, rewards_;
  py::array_t<bool> terminated_, truncated_, final_mask_, reset_mask_, all_;
  py::array final_objects_;  // (n,) objects: None, or a view of final_obs_'s row
  std::vector<py::array> row_views_;
  Fields info_, final_info_;
  py::dict info_dict_, reset_info_dict_, final_info_dict_, info_final_dict_;
  py::tuple result_, result_final_;
  std::mutex mutex_;
};

// ------------------------------------------------------------------- Policy

// A trained run's deterministic policy: act() is the agent's
// act_deterministic, one observation at a time, so the numbers are
// `aerograd eval`'s exactly (a batched product would sum in another order).
class PyPolicy {
 public:
  explicit PyPolicy(py::handle run_dir) : run_dir_(to_path(run_dir)), run_(apps::load_trained_run(run_dir_)) {
    const apps::PolicyNetwork net = apps::policy_network(*run_.agent);
    obs_scale_ = net.obs_scale;
    obs_dim_ = static_cast<int>(net.obs_scale.size());  // 16, or 24 for a run with the tilted rays
    dqn_ = dynamic_cast<rl::DqnAgent*>(run_.agent.get());
  }

  py::object act(py::handle obs) {
    bool single = false;
    const auto a = rows(obs, "Policy.act", single, obs_dim_);
    const py::ssize_t k = single ? 1 : a.shape(0);
    py::array_t<double> out(std::vector<py::ssize_t>{k, env::kActDim});
    const double* in = a.data();
    double* u = out.mutable_data();
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      Eigen::VectorXd o(obs_dim_);
      for (py::ssize_t r = 0; r < k; ++r) {
        for (int j = 0; j < obs_dim_; ++j) o(j) = in[r * obs_dim_ + j];
        const env::Vec3 action = apps::drone_action(*run_.agent, o);
        for (int j = 0; j < env::kActDim; ++j) u[r * env::kActDim + j] = action(j);
      }
    }
    if (single) return out[py::int_(0)];
    return out;
  }

  py::object act_index(py::handle obs) {
    if (!dqn_)
      throw std::invalid_argument("Policy.act_index: the run is " + run_.spec.algo +
                                  ": only a DQN policy has action indices (use act)");
    bool single = false;
    const auto a = rows(obs, "Policy.act_index", single, obs_dim_);
    const py::ssize_t k = single ? 1 : a.shape(0);
    py::array_t<std::int64_t> out(k);
    const double* in = a.data();
    std::int64_t* idx = out.mutable_data();
    {
      py::gil_scoped_release release;
      std::lock_guard<std::mutex> lock(mutex_);
      Eigen::VectorXd o(obs_dim_);
      for (py::ssize_t r = 0; r < k; ++r) {
        for (int j = 0; j < obs_dim_; ++j) o(j) = in[r * obs_dim_ + j];
        idx[r] = dqn_->greedy_action(o);
      }
    }
    if (single) return py::int_(idx[0]);
    return out;
  }

  const apps::TrainedRun& run() const { return run_; }
  const std::string& run_dir() const { return run_dir_; }
  bool discrete() const { return dqn_ != nullptr; }
  py::array_t<double> obs_scale() const {
    py::array_t<double> a(obs_dim_);
    for (int j = 0; j < obs_dim_; ++j) a.mutable_at(j) = obs_scale_[static_cast<std::size_t>(j)];
    return a;
  }

 private:
  static std::string to_path(py::handle v) {
    if (!py::isinstance<py::str>(v) && !py::hasattr(v, "__fspath__"))
      bad("Policy", "run_dir", show(v), "must be a path (str or os.PathLike)");
    const py::object p = py::module_::import("os").attr("fspath")(v);
    if (!py::isinstance<py::str>(p)) bad("Policy", "run_dir", show(v), "must be a path (str or os.PathLike)");
    const std::string s = p.cast<std::string>();
    if (s.empty() || s.find('\0') != std::string::npos) bad("Policy", "run_dir", show(v), "must be a non-empty path");
    return s;
  }

  // (d,) or (k, d) finite numbers (`single`: the first), read as rows of d,
  // the policy's observation size (16, or 24 with the tilted rays).
  static py::array_t<double, py::array::c_style | py::array::forcecast> rows(py::handle obs, const std::string& who,
                                                                             bool& single, int d_obs) {
    const std::string n = std::to_string(d_obs);
    const std::string what = "must have shape (" + n + ",) or (n, " + n + ")";
    const auto a = to_real_array(obs, who, "obs", what);
    if (!((a.ndim() == 1 && a.shape(0) == d_obs) || (a.ndim() == 2 && a.shape(1) == d_obs)))
      bad(who, "obs", "an array of " + shape_of(a), what);
    single = a.ndim() == 1;
    const double* d = a.data();
    for (py::ssize_t i = 0; i < a.size(); ++i)
      if (!std::isfinite(d[i])) {
        const std::string where = single ? "obs[" + std::to_string(i) + "]"
                                         : "obs[" + std::to_string(i / d_obs) + ", " +
                                               std::to_string(i % d_obs) + "]";
        bad(who, where, std::to_string(d[i]), "must be finite");
      }
    return a;
  }

  std::string run_dir_;
  apps::TrainedRun run_;
  std::vector<float> obs_scale_;
  int obs_dim_ = env::kObsDim;
  rl::DqnAgent* dqn_ = nullptr;
  std::mutex mutex_;
};

std::string layout_repr(const env::Layout& l) {
  std::ostringstream s;
  s << "Layout(" << l.obstacles.size() << " obstacles" << (l.obstacle_velocities.empty() ? "" : ", moving")
    << ", start=(" << l.start.x() << ", " << l.start.y() << ", " << l.start.z() << "), goal=(" << l.goal.x() << ", "
    << l.goal.y() << ", " << l.goal.z() << "))";
  return s.str();
}

[[noreturn]] void not_picklable(const std::string& name, const std::string& instead) {
  throw py::type_error("cannot pickle " + name + ": " + instead);
}

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "aerograd's C++ core: the drone environment, its vectorised form, scenarios and trained policies";
  m.attr("__version__") = AEROGRAD_VERSION;
  const std::string arch = AEROGRAD_ARCH;
  m.attr("build") = std::string(AEROGRAD_VERSION) + " (" + AEROGRAD_GIT_COMMIT + ", " +
                    (arch.empty() ? "the compiler's default -march" : "-march=" + arch) + ", " + AEROGRAD_COMPILER +
                    ", GEMM " + gemm::describe() + ")";
  m.attr("OBS_DIM") = env::kObsDim;
  m.attr("ACTION_DIM") = env::kActDim;
  m.attr("NUM_DISCRETE_ACTIONS") = env::kNumDiscreteActions;
  m.attr("MAX_VEC_COPIES") = PyVecEnv::kMaxCopies;

  using L = env::Layout;
  py::class_<L>(m, "Layout", "An arena: obstacle centres (m, 3), their velocities ((m, 3) or none), start, goal")
      .def(py::init([](py::handle obstacles, py::handle start, py::handle goal, py::handle velocities) {
             return make_layout(obstacles, start, goal, velocities);
           }),
           py::arg("obstacles"), py::arg("start"), py::arg("goal"), py::arg("obstacle_velocities") = py::none())
      .def_property_readonly("obstacles", [](py::handle l) { return points_array(live<L>(l, "Layout").obstacles); })
      .def_property_readonly("obstacle_velocities",
                             [](py::handle l) { return points_array(live<L>(l, "Layout").obstacle_velocities); })
      .def_property_readonly("start", [](py::handle l) { return vec_array(live<L>(l, "Layout").start); })
      .def_property_readonly("goal", [](py::handle l) { return vec_array(live<L>(l, "Layout").goal); })
      .def("__repr__",
           [](py::handle l) {
             try {
               return layout_repr(live<L>(l, "Layout"));
             } catch (const py::type_error&) {
               return std::string("Layout(<not initialised>)");
             }
           })
      .def(py::pickle([](py::handle l) { return layout_state(live<L>(l, "Layout")); },
                      [](const py::tuple& state) { return layout_from_state(state); }));

  using S = env::Scenario;
  py::class_<S>(m, "Scenario", "One arena with the environment's keyword arguments and step seed")
      .def_property_readonly("layout", [](py::handle s) { return live<S>(s, "Scenario").layout; })
      .def_property_readonly("seed", [](py::handle s) { return live<S>(s, "Scenario").seed; })
      .def_property_readonly("config", [](py::handle s) { return config_kwargs(live<S>(s, "Scenario").config); },
                             "DroneEnv keyword arguments (without seed)")
      .def(py::pickle(
          [](py::handle s) {
            const S& x = live<S>(s, "Scenario");
            return py::make_tuple(layout_state(x.layout), config_kwargs(x.config), x.seed);
          },
          [](const py::tuple& state) {
            const std::string who = "Scenario.__setstate__";
            if (!py::isinstance<py::tuple>(state) || py::len(state) != 3 || !py::isinstance<py::dict>(state[py::int_(1)]))
              bad(who, "state", show(state), "must be a tuple (layout, config, seed)");
            const py::tuple t = py::reinterpret_borrow<py::tuple>(state);
            S x;
            x.layout = layout_from_state(t[0]);
            x.config = config_from_kwargs(who, py::reinterpret_borrow<py::dict>(t[1]));
            x.seed = to_seed(t[2], who, "seed");
            return x;
          }));
  m.def(
      "load_scenario",
      [](py::handle path) {
        if (!py::isinstance<py::str>(path) && !py::hasattr(path, "__fspath__"))
          bad("load_scenario", "path", show(path), "must be a path (str or os.PathLike)");
        return env::load_scenario(py::module_::import("os").attr("fspath")(path).cast<std::string>());
      },
      py::arg("path"), "Reads a scenario JSON file (docs/environment.md)");

  m.def(
      "discrete_action",
      [](py::handle index) {
        return vec_array(env::discrete_action(static_cast<int>(to_int(index, "discrete_action", "index", 0, 26))));
      },
      py::arg("index"), "The u of DQN's action index i = 9 ix + 3 iy + iz");

  using E = PyDroneEnv;
  const char* en = "DroneEnv";
  py::class_<E>(m, "DroneEnv")
      .def(py::init<py::handle, py::handle, py::handle, py::handle, py::handle, py::handle, py::handle, py::handle,
                    py::handle, py::handle>(),
           py::arg("seed"), py::arg("obstacles"), py::arg("reward_mode"), py::arg("noise"), py::arg("wind"),
           py::arg("max_steps"), py::arg("obstacle_radius"), py::arg("obstacle_speed"),
           py::arg("domain_randomisation"), py::arg("tilted_rays") = false)
      .def("reset", [en](py::handle e, py::handle seed) { return live<E>(e, en).reset(seed); }, py::arg("seed") = py::none())
      .def("reset_to", [en](py::handle e, py::handle layout) { return live<E>(e, en).reset_to(layout); }, py::arg("layout"))
      .def("step", [en](py::handle e, py::handle action) { return live<E>(e, en).step(action); }, py::arg("action"))
      .def_property_readonly("position", [en](py::handle e) { return vec_array(live<E>(e, en).env().position()); })
      .def_property_readonly("velocity", [en](py::handle e) { return vec_array(live<E>(e, en).env().velocity()); })
      .def_property_readonly("battery", [en](py::handle e) { return live<E>(e, en).env().battery(); })
      .def_property_readonly("steps", [en](py::handle e) { return live<E>(e, en).env().steps(); })
      .def_property_readonly("episode_over", [en](py::handle e) { return live<E>(e, en).env().episode_over(); })
      .def_property_readonly("seed", [en](py::handle e) { return live<E>(e, en).env().seed(); })
      .def_property_readonly("layout", [en](py::handle e) { return live<E>(e, en).env().layout(); })
      .def_property_readonly("initial_layout", [en](py::handle e) { return live<E>(e, en).env().initial_layout(); })
      .def_property_readonly("obstacle_radius", [en](py::handle e) { return live<E>(e, en).env().obstacle_radius(); })
      .def_property_readonly("config", [en](py::handle e) { return config_kwargs(live<E>(e, en).env().config()); })
      .def(py::pickle([en](py::handle e) { return live<E>(e, en).get_state(); },
                      [](const py::tuple& state) { return E::from_state(state); }));

  using V = PyVecEnv;
  const char* vn = "VecEnv";
  py::class_<V>(m, "VecEnv")
      .def(py::init<py::handle, py::handle, py::handle, py::handle, py::handle, py::handle, py::handle, py::handle,
                    py::handle, py::handle, py::handle, py::handle>(),
           py::arg("n"), py::arg("seed"), py::arg("obstacles"), py::arg("reward_mode"), py::arg("noise"),
           py::arg("wind"), py::arg("max_steps"), py::arg("obstacle_radius"), py::arg("obstacle_speed"),
           py::arg("domain_randomisation"), py::arg("autoreset_mode"), py::arg("copy"))
      .def("reset", [vn](py::handle v, py::handle seed, py::handle options) { return live<V>(v, vn).reset(seed, options); },
           py::arg("seed") = py::none(), py::arg("options") = py::none())
      .def("step", [vn](py::handle v, py::handle actions) { return live<V>(v, vn).step(actions); }, py::arg("actions"))
      .def("close", [vn](py::handle v) { live<V>(v, vn).close(); })
      .def("layout", [vn](py::handle v, py::handle i) { return live<V>(v, vn).layout(i); }, py::arg("i"))
      .def_property_readonly("num_envs", [vn](py::handle v) { return live<V>(v, vn).size(); })
      .def_property_readonly("closed", [vn](py::handle v) { return live<V>(v, vn).closed(); })
      .def_property_readonly("copy", [vn](py::handle v) { return live<V>(v, vn).copies(); })
      .def_property_readonly("autoreset_mode", [vn](py::handle v) { return live<V>(v, vn).mode(); })
      .def_property_readonly("observations", [vn](py::handle v) { return live<V>(v, vn).observations(); })
      .def("__reduce__", [](py::handle) -> py::object {
        not_picklable("VecEnv", "its copies step in C++ into shared arrays; pickle the constructor's arguments and "
                                "make a new one");
      });

  using P = PyPolicy;
  const char* pn = "Policy";
  py::class_<P>(m, "Policy")
      .def(py::init<py::handle>(), py::arg("run_dir"))
      .def("act", [pn](py::handle p, py::handle obs) { return live<P>(p, pn).act(obs); }, py::arg("obs"))
      .def("act_index", [pn](py::handle p, py::handle obs) { return live<P>(p, pn).act_index(obs); }, py::arg("obs"))
      .def_property_readonly("algo", [pn](py::handle p) { return live<P>(p, pn).run().spec.algo; })
      .def_property_readonly("preset", [pn](py::handle p) { return live<P>(p, pn).run().spec.preset; })
      .def_property_readonly("seed", [pn](py::handle p) { return live<P>(p, pn).run().spec.seed; })
      .def_property_readonly("steps", [pn](py::handle p) { return live<P>(p, pn).run().spec.steps; })
      .def_property_readonly("run_dir", [pn](py::handle p) { return live<P>(p, pn).run_dir(); })
      .def_property_readonly("discrete", [pn](py::handle p) { return live<P>(p, pn).discrete(); })
      .def_property_readonly("obs_scale", [pn](py::handle p) { return live<P>(p, pn).obs_scale(); })
      .def_property_readonly("eval_seed", [pn](py::handle p) { return live<P>(p, pn).run().spec.eval_seed(); })
      .def_property_readonly("eval_config", [pn](py::handle p) { return config_kwargs(live<P>(p, pn).run().spec.eval_env); })
      .def("__reduce__", [](py::handle) -> py::object {
        not_picklable("Policy", "it holds a run's networks; pickle its run_dir and load it again with Policy.load");
      });
}
