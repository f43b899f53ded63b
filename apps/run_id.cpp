#include "run_id.hpp"

#include "algorithms.hpp"
#include "experiments.hpp"

#include <algorithm>
#include <charconv>
#include <stdexcept>
#include <vector>

namespace ag::apps {
namespace {

bool contains(const std::vector<std::string>& v, const std::string& x) {
  return std::find(v.begin(), v.end(), x) != v.end();
}

bool all_digits(const std::string& s) {
  return !s.empty() && s.find_first_not_of("0123456789") == std::string::npos;
}

// Decimal digits within 64 bits (every seed the tools accept); false for more.
bool read_seed(const std::string& s, std::uint64_t& out) {
  if (!all_digits(s)) return false;
  const auto [ptr, ec] = std::from_chars(s.data(), s.data() + s.size(), out);
  return ec == std::errc() && ptr == s.data() + s.size();
}

// The algorithms each group holds.
const std::vector<std::string>& group_algos(RunGroup g) {
  static const std::vector<std::string> main = {"sac", "td3", "crossq", "redq", "droq", "ppo", "dqn", "astar", "random"};
  static const std::vector<std::string> sac = {"sac"};
  static const std::vector<std::string> density = {"sac", "dqn", "astar"};
  static const std::vector<std::string> transfer = {"sac", "td3", "ppo", "dqn", "astar"};
  static const std::vector<std::string> safety = {"sac", "ppo", "astar"};
  static const std::vector<std::string> sample_efficiency = sample_efficiency_algos();
  switch (g) {
    case RunGroup::main: return main;
    case RunGroup::ablation:
    case RunGroup::robustness: return sac;
    case RunGroup::density: return density;
    case RunGroup::transfer: return transfer;
    case RunGroup::safety: return safety;
    case RunGroup::sample_efficiency: return sample_efficiency;
  }
  return main;
}

bool learned(const std::string& algo) { return algo != "astar" && algo != "random"; }

std::vector<std::string> condition_names() {
  std::vector<std::string> n;
  for (const auto& c : robustness_conditions()) n.push_back(c.name);
  return n;
}

// Why the id is not valid, or empty.
std::string check(const RunId& r) {
  if (!contains(group_algos(r.group), r.algo))
    return "algorithm '" + r.algo + "' has no runs in " + std::string(to_string(r.group));
  if (!r.preset.empty()) {
    if (!learned(r.algo)) return r.algo + " has no preset";
    if (!contains(preset_names(), r.preset)) return "unknown preset '" + r.preset + "'";
    if (!contains(algorithm_presets(r.algo), r.preset)) return r.algo + " has no preset '" + r.preset + "'";
  }
  switch (r.group) {
    case RunGroup::main:
    case RunGroup::density:
    case RunGroup::sample_efficiency:
      if (!r.variant.empty()) return "no variant in " + std::string(to_string(r.group));
      break;
    case RunGroup::ablation:
      if (!contains(ablation_modes(), r.variant)) return "unknown reward mode '" + r.variant + "'";
      break;
    case RunGroup::robustness:
      if (!contains(condition_names(), r.variant)) return "unknown condition '" + r.variant + "'";
      break;
    case RunGroup::transfer:
      if (!r.variant.empty() && !contains(transfer_variants(), r.variant))
        return "unknown transfer variant '" + r.variant + "' (allowed: none, dr, quadrotor)";
      if (!r.variant.empty() && r.algo != "sac") return "only sac is retrained in transfer";
      break;
    case RunGroup::safety: {
      if (learned(r.algo) && r.preset.empty()) return "a safety run names its preset (tuned or tuned-lag)";
      std::vector<std::string> variants;
      for (const auto& v : safety_variants())
        if (!v.name.empty()) variants.push_back(v.name);
      if (!r.variant.empty() && !contains(variants, r.variant)) return "unknown safety variant '" + r.variant + "'";
      if (!r.variant.empty() && !learned(r.algo)) return "A*+P has no safety variant";
      break;
    }
  }
  if (r.group == RunGroup::density) {
    const auto& levels = density_levels();
    if (r.obstacles == 8 || std::find(levels.begin(), levels.end(), r.obstacles) == levels.end())
      return "obstacle count " + std::to_string(r.obstacles) + " is not a density level of its own";
  } else if (r.obstacles != 8) {
    return "obstacle count " + std::to_string(r.obstacles) + " outside density";
  }
  return "";
}

}  // namespace

std::string_view to_string(RunGroup group) {
  switch (group) {
    case RunGroup::main: return "main";
    case RunGroup::ablation: return "ablation";
    case RunGroup::robustness: return "robustness";
    case RunGroup::density: return "density";
    case RunGroup::transfer: return "transfer";
    case RunGroup::safety: return "safety";
    case RunGroup::sample_efficiency: return "sample_efficiency";
  }
  return "main";
}

const char* run_id_forms() {
  return "main/ALGO[-PRESET]_sSEED, ablation/sac[-PRESET]_MODE_sSEED, robustness/sac[-PRESET]_COND_sSEED, "
         "density/ALGO[-PRESET]_oK_sSEED, transfer/ALGO[-PRESET][_dr|_quadrotor]_sSEED, "
         "safety/ALGO-PRESET[_VARIANT]_sSEED, sample_efficiency/ALGO[-PRESET]_sSEED";
}

std::string RunId::name() const {
  const std::string why = check(*this);
  if (!why.empty()) throw std::invalid_argument("run id: " + why + " (expected " + run_id_forms() + ")");
  std::string s = algo;
  if (!preset.empty()) s += "-" + preset;
  if (!variant.empty()) s += "_" + variant;
  if (group == RunGroup::density) s += "_o" + std::to_string(obstacles);
  return s + "_s" + std::to_string(seed);
}

std::string RunId::str() const { return std::string(to_string(group)) + "/" + name(); }

std::string RunId::plan_file() const { return "plan/" + std::string(to_string(group)) + "." + name() + ".json"; }

std::optional<RunId> RunId::parse(const std::string& id, std::string* reason) {
  auto fail = [&](const std::string& why) -> std::optional<RunId> {
    if (reason) *reason = "not a run id of the study (" + why + "; expected " + run_id_forms() + ")";
    return std::nullopt;
  };
  const auto slash = id.find('/');
  if (slash == std::string::npos) return fail("no group/ prefix");
  const std::string group = id.substr(0, slash);
  std::string rest = id.substr(slash + 1);
  RunId r;
  if (group == "main")
    r.group = RunGroup::main;
  else if (group == "ablation")
    r.group = RunGroup::ablation;
  else if (group == "robustness")
    r.group = RunGroup::robustness;
  else if (group == "density")
    r.group = RunGroup::density;
  else if (group == "transfer")
    r.group = RunGroup::transfer;
  else if (group == "safety")
    r.group = RunGroup::safety;
  else if (group == "sample_efficiency")
    r.group = RunGroup::sample_efficiency;
  else
    return fail("unknown group '" + group + "'");
  const auto s = rest.rfind("_s");
  if (s == std::string::npos || !all_digits(rest.substr(s + 2))) return fail("no _sSEED at the end");
  if (!read_seed(rest.substr(s + 2), r.seed)) return fail("the seed is beyond 18446744073709551615");
  rest = rest.substr(0, s);
  // rest = algo[-preset][_variant][_oK]
  if (r.group == RunGroup::density) {
    const auto o = rest.rfind("_o");
    if (o == std::string::npos || !all_digits(rest.substr(o + 2)) || rest.size() - o - 2 > 4)
      return fail("no _oK before the seed");
    r.obstacles = std::stoi(rest.substr(o + 2));
    rest = rest.substr(0, o);
  }
  std::string head = rest;
  if (r.group == RunGroup::ablation || r.group == RunGroup::robustness) {
    const auto u = rest.find('_');
    if (u == std::string::npos) return fail("no _MODE or _COND after the algorithm");
    head = rest.substr(0, u);
    r.variant = rest.substr(u + 1);
  } else if (r.group == RunGroup::transfer || r.group == RunGroup::safety) {
    const auto u = rest.find('_');
    if (u != std::string::npos) {  // the variant is optional here
      head = rest.substr(0, u);
      r.variant = rest.substr(u + 1);
    }
  }
  const auto dash = head.find('-');
  r.algo = head.substr(0, dash);
  if (dash != std::string::npos) {
    r.preset = head.substr(dash + 1);
    if (r.preset.empty()) return fail("an empty preset after '-'");
  }
  const std::string why = check(r);
  if (!why.empty()) return fail(why);
  if (r.str() != id) return fail("not written as " + r.str());  // e.g. a seed with a leading zero
  return r;
}

}  // namespace ag::apps
