// The paper's claims as records (paper.hpp): built here from the paper's
// numbers above them, so that a number is copied from the paper once.
#include "report/paper.hpp"

#include "experiments.hpp"

#include <cstdio>

namespace ag::apps::report {

const char* to_string(Metric m) {
  switch (m) {
    case Metric::success: return "success";
    case Metric::battery: return "battery";
    case Metric::steps_to_50: return "steps_to_50";
    case Metric::auc: return "auc";
  }
  return "";
}

const std::vector<Claim>& paper_claims() {
  static const std::vector<Claim> claims = [] {
    auto claim = [](std::string id, std::string source, std::string text) {
      Claim c;
      c.id = std::move(id);
      c.source = std::move(source);
      c.text = std::move(text);
      return c;
    };
    auto main = [](const std::string& algo, Metric m) { return Sample{Source::main, algo, m, "", 8}; };
    auto ablation = [](const std::string& mode, Metric m) { return Sample{Source::ablation, "sac", m, mode, 8}; };
    auto retrained = [](const std::string& c) { return Sample{Source::retrained, "sac", Metric::success, c, 8}; };
    auto not_retrained = [](const std::string& c) {
      return Sample{Source::not_retrained, "sac", Metric::success, c, 8};
    };
    auto density = [](const std::string& algo, int k) { return Sample{Source::density, algo, Metric::success, "", k}; };
    auto mean_sd = [&](std::string id, std::string source, std::string text, Sample s, double mean, double sd,
                      double n) {
      Claim c = claim(std::move(id), std::move(source), std::move(text));
      c.kind = ClaimKind::mean_sd;
      c.sample = std::move(s);
      c.mean = mean;
      c.sd = sd;
      c.n = n;
      return c;
    };
    auto value = [&](ClaimKind kind, std::string id, std::string source, std::string text, Sample s, double v) {
      Claim c = claim(std::move(id), std::move(source), std::move(text));
      c.kind = kind;
      c.sample = std::move(s);
      c.mean = v;
      return c;
    };
    auto family = [&](std::string id, std::string source, std::string text, ClaimKind kind,
                     std::vector<Comparison> comparisons, double bound = 0) {
      Claim c = claim(std::move(id), std::move(source), std::move(text));
      c.kind = kind;
      c.comparisons = std::move(comparisons);
      c.bound = bound;
      return c;
    };
    using paper::kTable7;
    std::vector<Claim> v;
    for (const auto& [algo, name] : std::vector<std::pair<std::string, std::string>>{
             {"sac", "SAC"}, {"ppo", "PPO"}, {"dqn", "DQN"}, {"astar", "A*+PID"}}) {
      const auto& t = kTable7.at(algo);
      char text[160];
      std::snprintf(text, sizeof text, "%s: %.1f ± %.1f %% success (5 seeds)", name.c_str(), t.success.mean,
                    t.success.sd);
      v.push_back(mean_sd("abstract." + algo + ".success", "abstract", text, main(algo, Metric::success),
                          t.success.mean, t.success.sd, 5));
      std::snprintf(text, sizeof text, "%s: %.1f ± %.1f %% battery used (5 seeds)", name.c_str(), t.battery.mean,
                    t.battery.sd);
      v.push_back(mean_sd("abstract." + algo + ".battery", "abstract", text, main(algo, Metric::battery),
                          t.battery.mean, t.battery.sd, 5));
    }
    {
      Claim c = claim("abstract.anova", "abstract, Table 6",
                      "One-way ANOVA over the success of SAC, PPO and DQN: F = 93.96, p < 0.001");
      c.kind = ClaimKind::anova;
      c.groups = {main("sac", Metric::success), main("ppo", Metric::success), main("dqn", Metric::success)};
      c.bound = 0.001;
      v.push_back(c);
    }
    const auto sr = Metric::success;
    const auto bat = Metric::battery;
    v.push_back(family("abstract.pairwise", "abstract, Table 6",
                       "All pairwise comparisons of success are significant after Bonferroni correction, in the "
                       "order SAC > PPO > DQN > A*+PID",
                       ClaimKind::pairs_bonferroni,
                       {{main("sac", sr), main("ppo", sr)},
                        {main("sac", sr), main("dqn", sr)},
                        {main("sac", sr), main("astar", sr)},
                        {main("ppo", sr), main("dqn", sr)},
                        {main("ppo", sr), main("astar", sr)},
                        {main("dqn", sr), main("astar", sr)}}));
    v.push_back(family("abstract.cohens_d", "abstract, Table 6",
                       "Cohen's d ≥ 3.6 for every pair of Table 6 (SAC–PPO 3.63, SAC–DQN 9.09, PPO–DQN 4.82)",
                       ClaimKind::min_effect,
                       {{main("sac", sr), main("ppo", sr)},
                        {main("sac", sr), main("dqn", sr)},
                        {main("ppo", sr), main("dqn", sr)}},
                       3.6));
    {
      std::vector<Comparison> parts;
      for (const auto& mode : ablation_modes()) {
        parts.push_back({ablation("full", sr), ablation(mode, sr), +1});
        parts.push_back({ablation("full", bat), ablation(mode, bat), -1});
      }
      v.push_back(family("abstract.ablation", "abstract, Table 8",
                         "Ablation confirms each reward component contributes independently: every reduced reward "
                         "gives lower success and higher battery use than the full reward",
                         ClaimKind::directional, parts));
    }
    {
      const auto& t = paper::kTable9.at("noise5_wind03");
      v.push_back(value(ClaimKind::at_least, "abstract.robustness", "abstract, Table 9",
                        "SAC maintains above 68.7 % success under combined sensor noise and wind without "
                        "retraining (Table 9: 68.7 ± 4.3, 3 seeds)",
                        not_retrained("noise5_wind03"), t.success.mean));
    }
    v.push_back(family("table7.pareto", "Table 7, section 4.1",
                       "SAC is best and Pareto-optimal: higher success and lower battery use than PPO, DQN and "
                       "A*+PID",
                       ClaimKind::directional,
                       {{main("sac", sr), main("ppo", sr), +1},
                        {main("sac", sr), main("dqn", sr), +1},
                        {main("sac", sr), main("astar", sr), +1},
                        {main("sac", bat), main("ppo", bat), -1},
                        {main("sac", bat), main("dqn", bat), -1},
                        {main("sac", bat), main("astar", bat), -1}}));
    v.push_back(family("table8.energy", "Table 8, conclusions",
                       "The energy-aware reward saves battery: 18.5 pp less than the conventional reward (24.2 % vs "
                       "42.7 %)",
                       ClaimKind::directional, {{ablation("full", bat), ablation("standard", bat), -1}}));
    for (const auto& mode : ablation_modes()) {
      const auto& t = paper::kTable8.at(mode);
      char text[200];
      std::snprintf(text, sizeof text, "Reward without %s: %+.1f pp success, %+.1f pp battery against the full reward (p %s)",
                    mode == "no_energy" ? "the energy penalty"
                    : mode == "no_bat_scale" ? "the battery-scaled goal bonus"
                                             : "either (the standard reward)",
                    t.delta_success, t.delta_battery, t.p);
      v.push_back(family("table8." + mode, "Table 8", text, ClaimKind::directional,
                         {{ablation("full", sr), ablation(mode, sr), +1},
                          {ablation("full", bat), ablation(mode, bat), -1}}));
    }
    {
      std::vector<Comparison> re, nre;
      for (const auto& c : robustness_conditions()) {
        re.push_back({retrained("clean"), retrained(c.name), +1});
        nre.push_back({not_retrained("clean"), not_retrained(c.name), +1});
      }
      v.push_back(family("table9.retrained", "Table 9",
                         "SAC's success drops under every condition (−3.8 to −13.5 pp), retrained under it",
                         ClaimKind::directional, re));
      v.push_back(family("table9.not_retrained", "Table 9, abstract",
                         "SAC's success drops under every condition (−3.8 to −13.5 pp), trained clean and not "
                         "retrained",
                         ClaimKind::directional, nre));
    }
    v.push_back(value(ClaimKind::single_value, "density.sac16", "conclusions, Figure 5b", "SAC keeps 58.3 % success at 16 obstacles",
                      density("sac", 16), paper::kDensity.at("sac").at(16)));
    v.push_back(value(ClaimKind::single_value, "density.dqn16", "conclusions, Figure 5b", "DQN keeps 32.8 % success at 16 obstacles",
                      density("dqn", 16), paper::kDensity.at("dqn").at(16)));
    v.push_back(family("density.sac_over_dqn", "conclusions, Figure 5b",
                       "At 16 obstacles SAC succeeds more often than DQN (58.3 % vs 32.8 %)", ClaimKind::directional,
                       {{density("sac", 16), density("dqn", 16), +1}}));
    v.push_back(family("density.trend", "Figure 5b",
                       "Success falls as obstacles are added: lower at 16 obstacles than at 4, for SAC and DQN",
                       ClaimKind::directional,
                       {{density("sac", 4), density("sac", 16), +1}, {density("dqn", 4), density("dqn", 16), +1}}));
    v.push_back(family("table10.steps", "Table 10, conclusions",
                       "SAC reaches 50 % success in the fewest steps: 72k vs PPO 118k and DQN 148k (2.06× faster "
                       "than DQN)",
                       ClaimKind::directional,
                       {{main("sac", Metric::steps_to_50), main("ppo", Metric::steps_to_50), -1},
                        {main("sac", Metric::steps_to_50), main("dqn", Metric::steps_to_50), -1}}));
    v.push_back(value(ClaimKind::single_value, "table10.sac_steps", "Table 10", "SAC reaches 50 % success at 72,000 steps",
                      main("sac", Metric::steps_to_50), paper::kTable10.at("sac").steps));
    v.push_back(family("table10.auc", "Table 10",
                       "SAC has the largest normalised AUC of the success curve: 0.742 vs PPO 0.618, DQN 0.481",
                       ClaimKind::directional,
                       {{main("sac", Metric::auc), main("ppo", Metric::auc), +1},
                        {main("sac", Metric::auc), main("dqn", Metric::auc), +1}}));
    return v;
  }();
  return claims;
}

const std::vector<Claim>& deployment_claims() {
  static const std::vector<Claim> claims = [] {
    auto transfer = [](const std::string& algo, const std::string& variant, const std::string& body) {
      Sample s{Source::transfer, algo, Metric::success, variant, 8};
      s.body = body;
      return s;
    };
    std::vector<Claim> v;
    Claim ordering;
    ordering.id = "4.4.ordering";
    ordering.source = "4.4";
    ordering.text = "The relative ordering of the algorithms is expected to generalise to higher-fidelity physics: "
                    "every pair ordered by success on the point mass keeps its order on the quadrotor";
    ordering.kind = ClaimKind::ordering;
    for (const char* algo : {"sac", "td3", "ppo", "dqn", "astar"}) ordering.groups.push_back(transfer(algo, "", "point_mass"));
    ordering.body = "quadrotor";
    v.push_back(ordering);
    auto range = [](std::string id, std::string text, Sample s, paper::GapRange g) {
      Claim c;
      c.id = std::move(id);
      c.source = "4.5, conclusions";
      c.text = std::move(text);
      c.kind = ClaimKind::range;
      c.sample = std::move(s);
      c.low = g.low;
      c.high = g.high;
      return c;
    };
    v.push_back(range("4.5.gap", "Without domain randomisation the sim-to-real gap of SAC's success is 15–20 pp",
                      transfer("sac", "", "gap"), paper::kGapWithoutRandomisation));
    v.push_back(range("4.5.gap_dr",
                      "Domain randomisation (obstacle sizes ±20 %, mass ±15 %, drag ±30 %) reduces SAC's gap to 8–12 pp",
                      transfer("sac", "dr", "gap"), paper::kGapWithRandomisation));
    return v;
  }();
  return claims;
}

const std::vector<Claim>& future_work_claims() {
  static const std::vector<Claim> claims = [] {
    auto sample = [](const std::string& algo, Metric m) { return Sample{Source::sample_efficiency, algo, m, "", 8}; };
    std::vector<Claim> v;
    for (const auto& [algo, who] : {std::pair<std::string, std::string>{"redq", "REDQ (Chen et al. 2021)"},
                                    std::pair<std::string, std::string>{"crossq", "CrossQ (Bhatt et al. 2024)"}}) {
      const std::string name = algo == "redq" ? "REDQ" : "CrossQ";
      Claim steps;
      steps.id = "future." + algo + ".steps_to_50";
      steps.source = "limitations 1; " + who;
      steps.text = name + " reaches 50 % success on the energy-aware task in fewer steps than SAC";
      steps.kind = ClaimKind::directional;
      steps.comparisons = {{sample(algo, Metric::steps_to_50), sample("sac", Metric::steps_to_50), -1}};
      v.push_back(steps);
      Claim auc;
      auc.id = "future." + algo + ".auc";
      auc.source = "limitations 1; " + who;
      auc.text = name + "'s learning curve lies above SAC's: a larger normalised AUC over the budget";
      auc.kind = ClaimKind::directional;
      auc.comparisons = {{sample(algo, Metric::auc), sample("sac", Metric::auc), +1}};
      v.push_back(auc);
      Claim final;
      final.id = "future." + algo + ".success";
      final.source = "limitations 1; " + who;
      final.text = name + " ends the budget at SAC's final success (equivalent within the margin)";
      final.kind = ClaimKind::equivalent;
      final.comparisons = {{sample(algo, Metric::success), sample("sac", Metric::success), +1}};
      v.push_back(final);
    }
    return v;
  }();
  return claims;
}

}  // namespace ag::apps::report
