// analyse(): the study's runs into the report's tables. Each fill_* function
// computes one struct of analysis.hpp; the selections they share (a method's
// main runs, the robustness and density seeds) are the Selection below, so
// that a table and the figure drawn from it pick the same runs.
#include "report/analysis.hpp"

#include "algorithms.hpp"
#include "experiments.hpp"
#include "run_files.hpp"

#include <aerograd/stats/corrections.hpp>
#include <aerograd/stats/descriptive.hpp>
#include <aerograd/stats/hypothesis.hpp>
#include <aerograd/stats/interval_estimates.hpp>
#include <aerograd/stats/permutation.hpp>

#include <algorithm>
#include <cmath>
#include <functional>
#include <stdexcept>

namespace ag::apps::report {

Stat describe(const std::vector<double>& v) {
  Stat s;
  s.n = v.size();
  if (v.empty()) return s;
  s.mean = stats::mean(v);
  if (v.size() >= 2) {
    s.sd = stats::sample_sd(v);
    const auto ci = stats::mean_confidence_interval(v, 0.95);
    s.lower = ci.lower;
    s.upper = ci.upper;
  }
  return s;
}

namespace {

// The methods of the pairwise comparisons (the random policy is a sanity check, not a contender).
const std::vector<std::string> kCompared = {"sac", "td3", "ppo", "dqn", "astar"};
const std::vector<std::string> kLearners = {"sac", "td3", "ppo", "dqn"};
const std::vector<std::string> kModes = {"full", "no_energy", "no_bat_scale", "standard"};

std::string method_type(const std::string& algo) {
  if (algo == "sac" || algo == "td3") return "DRL (off-policy)";
  if (algo == "ppo") return "DRL (on-policy)";
  if (algo == "dqn") return "DRL (discrete)";
  if (algo == "astar") return "Classical (map-based)";
  return "baseline";
}

using Runs = std::vector<const Run*>;

std::vector<double> scores(const Runs& runs, double Score::*field) {
  std::vector<double> v;
  for (const Run* r : runs) v.push_back(r->eval.*field);
  return v;
}

std::vector<double> condition_scores(const Runs& runs, const std::string& cond, double Score::*field) {
  std::vector<double> v;
  for (const Run* r : runs) {
    const auto it = r->conditions.find(cond);
    if (it != r->conditions.end()) v.push_back(it->second.*field);
  }
  return v;
}

Runs on_seeds(const Runs& runs, const std::set<std::uint64_t>& seeds) {
  Runs out;
  for (const Run* r : runs)
    if (seeds.count(r->rid.seed)) out.push_back(r);
  return out;
}

double welch_p(const std::vector<double>& a, const std::vector<double>& b) {
  if (a.size() < 2 || b.size() < 2) return kNaN;
  try {
    return stats::welch_t_test(a, b).p;
  } catch (const std::invalid_argument&) {
    return kNaN;
  }
}

// The runs and methods of a study as the tables select them.
class Selection {
 public:
  explicit Selection(const Study& study) : study_(study) {}

  Runs select(const std::function<bool(const Run&)>& keep) const {
    Runs out;
    for (const auto& r : study_.runs)
      if (keep(r)) out.push_back(&r);
    return out;
  }
  // The main runs of a method (its key).
  Runs main_runs(const std::string& key) const {
    return select([&](const Run& r) { return r.rid.group == RunGroup::main && r.method == key; });
  }
  // The study's methods of these algorithms, in the study's order; an
  // algorithm without a run gets a placeholder method (key = algo) when
  // `placeholders` (so a table keeps the paper's column).
  std::vector<Method> methods_of(const std::vector<std::string>& algos, bool placeholders = false) const {
    std::vector<Method> out;
    for (const auto& a : algos) {
      bool found = false;
      for (const auto& m : study_.methods)
        if (m.algo == a) {
          out.push_back(m);
          found = true;
        }
      if (!found && placeholders) out.push_back({a, a, "", display(a)});
    }
    return out;
  }
  std::string label(const std::string& key) const {
    for (const auto& m : study_.methods)
      if (m.key == key) return m.label;
    return display(key);
  }
  // The method of `algo` at the preset of method `like` (or the only one of that algorithm).
  std::optional<Method> counterpart(const std::string& algo, const Method& like) const {
    const auto ms = methods_of({algo});
    for (const auto& m : ms)
      if (m.preset == like.preset) return m;
    if (ms.size() == 1) return ms.front();
    return std::nullopt;
  }
  std::set<std::uint64_t> seeds_of(RunGroup group) const {
    std::set<std::uint64_t> s;
    for (const auto& r : study_.runs)
      if (r.rid.group == group) s.insert(r.rid.seed);
    return s;
  }
  // Table 8: a reward mode's runs; "full" is the main runs.
  Runs ablation_runs(const std::string& mode, const std::string& key) const {
    if (mode == "full") return main_runs(key);
    return select([&](const Run& r) {
      return r.rid.group == RunGroup::ablation && r.method == key && r.rid.variant == mode;
    });
  }
  // The SAC methods of Tables 8 and 9 (SAC alone when the study has none).
  std::vector<Method> sac_methods() const { return methods_of({"sac"}, true); }
  // The seeds of a SAC method's robustness runs; its main seeds if it has none.
  std::set<std::uint64_t> robustness_seeds(const std::string& key) const {
    std::set<std::uint64_t> s;
    for (const auto& r : study_.runs)
      if (r.rid.group == RunGroup::robustness && r.method == key) s.insert(r.rid.seed);
    if (s.empty())
      for (const Run* r : main_runs(key)) s.insert(r->rid.seed);
    return s;
  }
  Runs retrained_runs(const std::string& key, const std::string& condition) const {
    return on_seeds(select([&](const Run& r) {
                      return r.rid.group == RunGroup::robustness && r.method == key && r.rid.variant == condition;
                    }),
                    robustness_seeds(key));
  }
  // The density seeds: those of any density run, else every main seed.
  std::set<std::uint64_t> density_seeds() const {
    auto s = seeds_of(RunGroup::density);
    if (s.empty()) s = seeds_of(RunGroup::main);
    return s;
  }
  Runs density_runs(const std::string& key, int k) const {
    if (k == 8) return on_seeds(main_runs(key), density_seeds());
    return select([&](const Run& r) {
      return r.rid.group == RunGroup::density && r.method == key && r.rid.obstacles == k;
    });
  }

  const Study& study() const { return study_; }

 private:
  const Study& study_;
};

// ---------------------------------------------------------------- head

Overview fill_overview(const Selection& sel) {
  const Study& study = sel.study();
  Overview o;
  o.complete = study.runs.size();
  for (const auto& r : study.runs) ++o.per_group[r.group()];
  // The expected runs are the study plan for the seeds seen in any run.
  for (const auto& r : study.runs) o.plan_seeds.insert(r.rid.seed);
  StudyOptions plan_options;
  plan_options.seeds.assign(o.plan_seeds.begin(), o.plan_seeds.end());
  // A group run on fewer seeds than main (experiment --ablation-seeds,
  // --robustness-seeds, --density-seeds: the first so many) is expected on
  // as many as it has; a group with no run keeps the default count.
  auto seen = [&](RunGroup g) { return static_cast<int>(sel.seeds_of(g).size()); };
  if (const int n = seen(RunGroup::ablation); n > 0 && n < static_cast<int>(o.plan_seeds.size()))
    plan_options.ablation_seeds = n;
  if (const int n = seen(RunGroup::robustness); n > 0) plan_options.robustness_seeds = n;
  if (const int n = seen(RunGroup::density); n > 0) plan_options.density_seeds = n;
  std::vector<std::string> presets;
  for (const auto& p : study.presets)
    if (std::find(preset_names().begin(), preset_names().end(), p) != preset_names().end()) presets.push_back(p);
  if (!presets.empty()) plan_options.presets = presets;
  plan_options.preset_in_ids = study.preset_in_ids;
  // A study of transfer runs alone (docs/quadrotor.md) is expected to hold
  // the transfer plan: its seeds, and the seeds SAC was retrained on.
  const bool transfer_only = !study.runs.empty() && std::all_of(study.runs.begin(), study.runs.end(), [](const Run& r) {
    return r.rid.group == RunGroup::transfer;
  });
  if (transfer_only) {
    std::set<std::uint64_t> seeds, retrained;
    for (const auto& r : study.runs) {
      (r.rid.variant.empty() ? seeds : retrained).insert(r.rid.seed);
      plan_options.train_on_quadrotor = plan_options.train_on_quadrotor || r.rid.variant == "quadrotor";
    }
    o.plan_seeds = seeds;
    plan_options.seeds.assign(seeds.begin(), seeds.end());
    plan_options.retrain_seeds.assign(retrained.begin(), retrained.end());
  }
  // A study of sample_efficiency runs alone holds that group's plan.
  const bool future_only = !study.runs.empty() && std::all_of(study.runs.begin(), study.runs.end(), [](const Run& r) {
    return r.rid.group == RunGroup::sample_efficiency;
  });
  std::set<std::string> found;
  for (const auto& r : study.runs) found.insert(r.id);
  const char* plan = transfer_only ? "transfer" : future_only ? "sample_efficiency" : "all";
  for (const auto& planned : plan_experiment(plan, plan_options))
    // (the transfer plan's main runs, whose policies it evaluates, belong to their own study)
    if (!found.count(planned.id) && (!transfer_only || planned.run.group == RunGroup::transfer))
      o.missing.push_back(planned.run);
  std::sort(o.missing.begin(), o.missing.end(), [](const RunId& a, const RunId& b) { return a.str() < b.str(); });
  o.incomplete = study.incomplete;
  o.ignored = study.ignored;
  return o;
}

// ---------------------------------------------------------------- Table 5

PerSeedTable fill_per_seed(const Selection& sel) {
  PerSeedTable t;
  t.seeds = sel.seeds_of(RunGroup::main);
  std::vector<Method> methods = sel.methods_of({"sac", "ppo", "dqn"}, true);
  for (const auto& m : sel.methods_of({"td3", "astar"}))
    if (!sel.main_runs(m.key).empty()) methods.push_back(m);
  std::set<std::uint64_t> rows = t.seeds;
  for (const auto& [m, per] : paper::kTable5PerSeed)
    for (const auto& [seed, v] : per) rows.insert(seed);
  t.rows.assign(rows.begin(), rows.end());
  for (const auto& m : methods) {
    PerSeedColumn c;
    c.method = m;
    const auto runs = sel.main_runs(m.key);
    for (const Run* r : runs) c.runs[r->rid.seed] = r->eval;
    c.success = describe(scores(runs, &Score::success));
    c.crash = describe(scores(runs, &Score::crash));
    c.out_of_bounds = describe(scores(runs, &Score::out_of_bounds));
    c.battery = describe(scores(runs, &Score::battery));
    if (const auto it = paper::kTable5PerSeed.find(m.algo); it != paper::kTable5PerSeed.end()) c.paper_per_seed = it->second;
    // The paper's Table 5 has no A*+P column, so no mean either.
    if (const auto it = paper::kTable7.find(m.algo); it != paper::kTable7.end() && m.algo != "astar") {
      c.paper_success = it->second.success;
      c.paper_battery = it->second.battery;
    }
    t.columns.push_back(std::move(c));
  }
  return t;
}

// ---------------------------------------------------------------- Table 6

Anova anova(const StatisticsTable& t, const std::vector<std::string>& keys, const std::string& title,
            bool paper_methods) {
  Anova a;
  a.title = title;
  a.paper_methods = paper_methods;
  std::vector<std::vector<double>> g;
  for (const auto& grp : t.groups)
    if (std::find(keys.begin(), keys.end(), grp.method.key) != keys.end()) {
      g.push_back(grp.values);
      a.labels.push_back(grp.method.label);
    }
  if (g.size() < 2) {
    a.state = Anova::State::too_few_groups;
    return a;
  }
  try {
    const auto r = stats::one_way_anova(g);
    a.state = Anova::State::computed;
    a.f = r.f;
    a.df_between = r.df_between;
    a.df_within = r.df_within;
    a.p = r.p;
  } catch (const std::invalid_argument& e) {
    a.state = Anova::State::undefined;
    a.undefined = e.what();
  }
  return a;
}

StatisticsTable fill_statistics(const Selection& sel, const AnalysisOptions& options) {
  StatisticsTable t;
  for (const auto& m : sel.methods_of(kCompared)) {
    const auto v = scores(sel.main_runs(m.key), &Score::success);
    if (v.size() >= 2)
      t.groups.push_back({m, v});
    else if (!v.empty())
      t.too_few.push_back(m.label);
  }
  const auto& groups = t.groups;
  for (std::size_t i = 0; i < groups.size(); ++i)
    for (std::size_t j = i + 1; j < groups.size(); ++j) {
      PairTest p;
      p.first = groups[i].method;
      p.second = groups[j].method;
      p.delta = stats::mean(groups[i].values) - stats::mean(groups[j].values);
      try {
        const auto st = stats::student_t_test(groups[i].values, groups[j].values);
        const auto wt = stats::welch_t_test(groups[i].values, groups[j].values);
        p.t = st.t;
        p.df = st.df;
        p.p = st.p;
        p.welch_t = wt.t;
        p.welch_df = wt.df;
        p.welch_p = wt.p;
        p.d = stats::cohens_d(groups[i].values, groups[j].values);
        p.effect = std::string(stats::to_string(stats::effect_size_category(p.d)));
      } catch (const std::invalid_argument& e) {
        p.undefined = e.what();
      }
      try {
        p.exact_p = stats::permutation_test(groups[i].values, groups[j].values).p_two_sided;
      } catch (const std::invalid_argument&) {  // more splits than are enumerated
      }
      if (const auto c = paper::kTable6.find({p.first.algo, p.second.algo}); c != paper::kTable6.end())
        p.paper = c->second;
      t.pairs.push_back(p);
    }
  // The family is every pair whose test is defined; the paper's was 3 pairs.
  std::vector<double> raw;
  for (const auto& p : t.pairs)
    if (p.undefined.empty()) raw.push_back(p.p);
  t.corrected = raw.size();
  if (!raw.empty()) {
    const auto bonf = stats::bonferroni(raw);
    const auto holm = stats::holm(raw);
    std::size_t k = 0;
    for (auto& p : t.pairs)
      if (p.undefined.empty()) {
        p.p_bonferroni = bonf.adjusted_p[k];
        p.p_holm = holm.adjusted_p[k];
        ++k;
      }
  }
  // With n runs against n, the most extreme of the C(2n, n) rank splits gives
  // an exact two-sided p of 2 / C(2n, n): the floor of any rank test.
  if (!groups.empty()) {
    const std::size_t n = groups.front().values.size();
    bool equal = true;
    for (const auto& g : groups) equal = equal && g.values.size() == n;
    if (equal) {
      double splits = 1;
      for (std::size_t k = 1; k <= n; ++k) splits = splits * static_cast<double>(n + k) / static_cast<double>(k);
      t.rank_floor = RankFloor{n, splits};
    }
  }

  // One-way ANOVA: the paper's three methods at each preset of the study (A*+P has none), and every compared method.
  std::vector<std::string> presets = sel.study().presets;
  if (presets.empty()) presets.push_back("");
  t.anova_by_preset = presets.size() > 1;
  for (const auto& preset : presets) {
    std::vector<std::string> keys;
    for (const auto& m : sel.methods_of({"sac", "ppo", "dqn"}))
      if (m.preset == preset || sel.methods_of({m.algo}).size() == 1) keys.push_back(m.key);
    const std::string title = t.anova_by_preset ? "the paper's methods at " + preset : "the paper's methods";
    t.anova_paper.push_back({preset, anova(t, keys, title, true)});
  }
  std::vector<std::string> compared;
  for (const auto& m : sel.methods_of(kCompared)) compared.push_back(m.key);
  t.anova_all = anova(t, compared, "all compared methods", false);

  // rliable's view: IQM with a bootstrap CI, and P(SAC > X) for each SAC method.
  t.resamples = options.bootstrap_resamples;
  t.seed = options.bootstrap_seed;
  std::vector<std::size_t> sacs;  // indices into groups
  for (std::size_t k = 0; k < groups.size(); ++k)
    if (groups[k].method.algo == "sac") {
      sacs.push_back(k);
      t.sac_columns.push_back(groups[k].method);
    }
  for (std::size_t k = 0; k < groups.size(); ++k) {
    const auto& g = groups[k];
    stats::BootstrapOptions bo;
    bo.resamples = options.bootstrap_resamples;
    bo.seed = options.bootstrap_seed + k;
    const auto iqm = stats::iqm_bootstrap_ci(g.values, bo);
    IqmRow row;
    row.method = g.method;
    row.runs = g.values.size();
    row.iqm = {iqm.point, iqm.lower, iqm.upper};
    for (std::size_t j = 0; j < sacs.size(); ++j) {
      if (sacs[j] == k) {
        row.improvement.push_back(std::nullopt);
        continue;
      }
      bo.seed = options.bootstrap_seed + 100 * (j + 1) + k;
      const auto p = stats::probability_of_improvement_ci(groups[sacs[j]].values, g.values, bo);
      row.improvement.push_back(Interval{p.point, p.lower, p.upper});
    }
    t.iqm.push_back(std::move(row));
  }
  return t;
}

// ---------------------------------------------------------------- Table 7

MainTable fill_main(const Selection& sel) {
  MainTable t;
  for (const auto& method : sel.methods_of(kMethods, true)) {
    const auto runs = sel.main_runs(method.key);
    const auto claim = paper::kTable7.find(method.algo);
    if (runs.empty() && claim == paper::kTable7.end()) continue;
    MainRow row;
    row.method = method;
    row.type = method_type(method.algo);
    row.runs = runs.size();
    row.success = describe(scores(runs, &Score::success));
    row.crash = describe(scores(runs, &Score::crash));
    row.out_of_bounds = describe(scores(runs, &Score::out_of_bounds));
    row.battery = describe(scores(runs, &Score::battery));
    row.ret = describe(scores(runs, &Score::ret));
    if (claim != paper::kTable7.end()) row.paper = claim->second;
    t.rows.push_back(std::move(row));
  }
  return t;
}

// ---------------------------------------------------------------- Table 8

AblationTable fill_ablation(const Selection& sel) {
  AblationTable t;
  for (const auto& sac : sel.sac_methods()) {
    AblationBlock b;
    b.sac = sac;
    const auto full = sel.ablation_runs("full", sac.key);
    const auto full_sr = scores(full, &Score::success), full_bat = scores(full, &Score::battery);
    for (const auto& mode : kModes) {
      const auto runs = sel.ablation_runs(mode, sac.key);
      const auto sr = scores(runs, &Score::success), bat = scores(runs, &Score::battery);
      AblationRow row;
      row.mode = mode;
      row.runs = runs.size();
      row.success = describe(sr);
      row.crash = describe(scores(runs, &Score::crash));
      row.out_of_bounds = describe(scores(runs, &Score::out_of_bounds));
      row.battery = describe(bat);
      const bool is_full = mode == "full";
      row.delta_success = is_full || sr.empty() || full_sr.empty() ? kNaN : row.success.mean - stats::mean(full_sr);
      row.delta_battery = is_full || bat.empty() || full_bat.empty() ? kNaN : row.battery.mean - stats::mean(full_bat);
      row.p_success = is_full ? kNaN : welch_p(sr, full_sr);
      row.p_battery = is_full ? kNaN : welch_p(bat, full_bat);
      row.paper = paper::kTable8.at(mode);
      b.rows.push_back(std::move(row));
    }
    t.blocks.push_back(std::move(b));
  }
  return t;
}

// ---------------------------------------------------------------- Table 9

RobustnessTable fill_robustness(const Selection& sel) {
  RobustnessTable t;
  std::vector<Condition> all = {{"clean", 0.0, 0.0}};
  for (const auto& c : robustness_conditions()) all.push_back(c);
  for (const auto& sac : sel.sac_methods()) {
    RobustnessBlock b;
    b.sac = sac;
    b.seeds = sel.robustness_seeds(sac.key);
    const auto clean = on_seeds(sel.main_runs(sac.key), b.seeds);
    const Stat clean_sr = describe(scores(clean, &Score::success));
    const Stat clean_crash = describe(scores(clean, &Score::crash));
    const Stat clean_oob = describe(scores(clean, &Score::out_of_bounds));
    const Stat clean_bat = describe(scores(clean, &Score::battery));
    for (const auto& c : all) {
      RobustnessRow row;
      row.condition = c;
      if (c.name == "clean") {
        row.retrained_success = row.not_retrained_success = clean_sr;
        row.retrained_crash = row.not_retrained_crash = clean_crash;
        row.retrained_out_of_bounds = row.not_retrained_out_of_bounds = clean_oob;
        row.retrained_battery = row.not_retrained_battery = clean_bat;
      } else {
        const auto retrained = sel.retrained_runs(sac.key, c.name);
        row.retrained_success = describe(scores(retrained, &Score::success));
        row.retrained_crash = describe(scores(retrained, &Score::crash));
        row.retrained_out_of_bounds = describe(scores(retrained, &Score::out_of_bounds));
        row.retrained_battery = describe(scores(retrained, &Score::battery));
        row.not_retrained_success = describe(condition_scores(clean, c.name, &Score::success));
        row.not_retrained_crash = describe(condition_scores(clean, c.name, &Score::crash));
        row.not_retrained_out_of_bounds = describe(condition_scores(clean, c.name, &Score::out_of_bounds));
        row.not_retrained_battery = describe(condition_scores(clean, c.name, &Score::battery));
        row.retrained_drop = row.retrained_success.mean - clean_sr.mean;
        row.not_retrained_drop = row.not_retrained_success.mean - clean_sr.mean;
      }
      row.paper = paper::kTable9.at(c.name);
      b.rows.push_back(std::move(row));
    }
    t.blocks.push_back(std::move(b));
  }
  return t;
}

// ---------------------------------------------------------------- Table 10

SampleEfficiencyTable fill_efficiency(const Selection& sel) {
  SampleEfficiencyTable t;
  const auto learners = sel.methods_of(kLearners, true);
  std::map<std::string, double> mean_steps;  // by method key
  for (const auto& method : learners) {
    EfficiencyRow row;
    row.method = method;
    std::vector<double> steps, aucs;
    for (const Run* r : sel.main_runs(method.key)) {
      if (r->curve.empty()) continue;
      ++row.runs;
      row.last_step = std::max(row.last_step, r->curve.back().step);
      const auto s = steps_to_threshold(r->curve, 0.5);
      const auto auc = normalised_auc(r->curve);
      if (s) steps.push_back(*s);
      if (auc) aucs.push_back(*auc);
      row.per_run[r->id] = {s, auc};
    }
    row.reached = steps.size();
    row.steps = describe(steps);
    row.auc = describe(aucs);
    if (const auto c = paper::kTable10.find(method.algo); c != paper::kTable10.end()) row.paper = c->second;
    mean_steps[method.key] = row.steps.mean;
    t.rows.push_back(std::move(row));
  }
  for (auto& row : t.rows) {
    // DQN at the same preset (or the study's only DQN).
    const auto dqn = sel.counterpart("dqn", row.method);
    const auto it = dqn ? mean_steps.find(dqn->key) : mean_steps.end();
    const double dqn_steps = it != mean_steps.end() ? it->second : kNaN;
    row.relative = row.reached > 0 && std::isfinite(dqn_steps) ? dqn_steps / row.steps.mean : kNaN;
  }
  return t;
}

// ---------------------------------------------------------------- density

DensityTable fill_density(const Selection& sel) {
  DensityTable t;
  t.seeds = sel.density_seeds();
  t.levels = density_levels();
  for (const auto& m : sel.methods_of({"sac", "dqn", "astar"}, true)) {
    DensityColumn c;
    c.method = m;
    for (int k : t.levels) {
      const auto runs = sel.density_runs(m.key, k);
      c.success[k] = describe(scores(runs, &Score::success));
      c.crash[k] = describe(scores(runs, &Score::crash));
      c.out_of_bounds[k] = describe(scores(runs, &Score::out_of_bounds));
    }
    if (const auto pa = paper::kDensity.find(m.algo); pa != paper::kDensity.end()) c.paper = pa->second;
    t.columns.push_back(std::move(c));
  }
  return t;
}

// ---------------------------------------------------------------- the figures' own data

// Mean and sd over runs of a per-step curve value at every step any run
// has, with the ±1 sd band clipped to [0, 100].
std::vector<CurveBand> bands(const Runs& runs, bool battery) {
  std::map<double, std::vector<double>> at;
  for (const Run* r : runs)
    for (const auto& p : r->curve) {
      const double v = battery ? p.battery_used : 100.0 * p.success_rate;
      if (std::isfinite(v)) at[p.step].push_back(v);
    }
  auto clip = [](double v) { return std::min(100.0, std::max(0.0, v)); };
  std::vector<CurveBand> out;
  for (const auto& [step, v] : at) {
    CurveBand b;
    b.step = step;
    b.sd = v.size() >= 2 ? stats::sample_sd(v) : 0.0;
    b.mean = stats::mean(v);
    b.runs = v.size();
    b.low = clip(b.mean - b.sd);
    b.high = clip(b.mean + b.sd);
    out.push_back(b);
  }
  return out;
}

// The sample trajectories: SAC's episodes first (the paper shows SAC);
// other methods only when SAC has no recorded episode of that outcome.
void pick_trajectories(const Selection& sel, FigureData& f) {
  for (const auto& m : sel.methods_of(kMethods)) {
    for (const Run* r : sel.main_runs(m.key))
      for (auto& e : recorded_episodes(*r)) {
        auto& slot = e.success ? f.success : f.failure;
        if (!slot) slot = SampleEpisode{sel.label(r->method), r->id, e};
      }
    if (f.success && f.failure) break;
  }
}

FigureData fill_figures(const Selection& sel) {
  FigureData f;
  for (const auto& m : sel.methods_of(kLearners)) {
    const auto runs = sel.select([&](const Run& r) {
      return r.rid.group == RunGroup::main && r.method == m.key && !r.curve.empty();
    });
    if (runs.empty()) continue;
    LearningCurves c;
    c.method = m;
    c.success = bands(runs, false);
    c.battery = bands(runs, true);
    for (const Run* r : runs) {
      RunCurve rc;
      rc.id = r->id;
      rc.seed = r->rid.seed;
      for (const auto& p : r->curve) {
        rc.steps.push_back(p.step);
        rc.success.push_back(100.0 * p.success_rate);
        rc.battery.push_back(p.battery_used);
      }
      c.runs.push_back(std::move(rc));
    }
    f.learning.push_back(std::move(c));
  }
  for (const auto& m : sel.methods_of(kMethods)) {
    const auto runs = sel.main_runs(m.key);
    if (runs.empty()) continue;
    TradeoffMethod t;
    t.method = m;
    for (const Run* r : runs) t.runs.push_back({r->eval.battery, r->eval.success, r->eval.crash, r->rid.seed});
    t.battery = describe(scores(runs, &Score::battery));
    t.success = describe(scores(runs, &Score::success));
    t.crash = describe(scores(runs, &Score::crash));
    f.tradeoff.push_back(std::move(t));
  }
  for (const std::string algo : {"sac", "ppo", "dqn", "astar"}) {
    const auto& c = paper::kTable7.at(algo);
    f.tradeoff_paper.push_back({"paper " + display(algo), c.battery, c.success});
  }
  pick_trajectories(sel, f);
  return f;
}

// A run's evaluation episodes that ended by a crash or out of bounds, and
// how many it has (eval.json's "episodes", which load_study checked).
std::pair<std::set<int>, int> crash_episodes(const Run& r) {
  const auto eval = read_json(r.dir / "eval.json");
  std::set<int> out;
  int i = 0;
  for (const auto& e : eval.at("episodes")) {
    if (e.value("crash", false) || e.value("out_of_bounds", false)) out.insert(i);
    ++i;
  }
  return {out, i};
}

// A recorded path can be replayed against the arena of its reset only when
// the obstacles stand still and have the nominal radius.
bool static_arena(const Run& r) {
  const auto eval = read_json(r.dir / "eval.json");
  const auto env = eval.value("eval_env", nlohmann::json::object());
  return env.value("obstacle_speed", 0.0) == 0.0 && !env.value("domain_randomisation", false);
}

CrashTable fill_crashes(const Selection& sel) {
  CrashTable t;
  for (const auto& m : sel.methods_of(kLearners)) {
    const auto runs = sel.main_runs(m.key);
    if (runs.empty()) continue;
    CrashMethod cm;
    cm.method = m;
    std::vector<double> speeds;
    for (const Run* r : runs) {
      const auto [crashed, episodes] = crash_episodes(*r);
      cm.episodes += episodes;
      cm.crashes += static_cast<int>(crashed.size());
      if (crashed.empty() || !static_arena(*r)) continue;
      for (const auto& e : recorded_episodes(*r)) {
        if (!crashed.count(e.episode)) continue;
        std::vector<env::Vec3> path, obstacles;
        for (const auto& q : e.path) path.emplace_back(q[0], q[1], q[2]);
        for (const auto& c : e.obstacles) obstacles.emplace_back(c[0], c[1], c[2]);
        CrashRow row{m.key, r->id, e.episode, {}};
        try {
          row.crash = analyse_crash(path, obstacles, e.obstacle_radius);
        } catch (const std::invalid_argument& x) {
          throw std::runtime_error((r->dir / "trajectories.csv").string() + ": episode " +
                                   std::to_string(e.episode) + ": " + x.what());
        }
        ++cm.recorded;
        ++cm.categories[row.crash.category];
        speeds.push_back(row.crash.contact_speed);
        t.rows.push_back(std::move(row));
      }
    }
    if (!speeds.empty()) {
      std::sort(speeds.begin(), speeds.end());
      const std::size_t n = speeds.size();
      cm.median_speed = n % 2 ? speeds[n / 2] : 0.5 * (speeds[n / 2 - 1] + speeds[n / 2]);
    }
    t.methods.push_back(std::move(cm));
  }
  return t;
}

// ---------------------------------------------------------------- the sample_efficiency group

std::optional<FutureWorkTable> fill_future_work(const Selection& sel) {
  const auto group = sel.select([](const Run& r) { return r.rid.group == RunGroup::sample_efficiency; });
  if (group.empty()) return std::nullopt;
  FutureWorkTable t;
  for (const Run* r : group) t.seeds.insert(r->rid.seed);
  for (const auto& m : sel.methods_of(sample_efficiency_algos())) {
    const auto runs = sel.select(
        [&](const Run& r) { return r.rid.group == RunGroup::sample_efficiency && r.method == m.key; });
    if (runs.empty()) continue;
    FutureWorkRow row;
    row.method = m;
    std::vector<double> s50, s80, aucs;
    for (const Run* r : runs) {
      if (r->curve.empty()) continue;
      ++row.runs;
      row.last_step = std::max(row.last_step, r->curve.back().step);
      if (const auto s = steps_to_threshold(r->curve, 0.5)) s50.push_back(*s);
      if (const auto s = steps_to_threshold(r->curve, 0.8)) s80.push_back(*s);
      if (const auto a = normalised_auc(r->curve)) aucs.push_back(*a);
    }
    row.reached_50 = s50.size();
    row.reached_80 = s80.size();
    row.steps_50 = describe(s50);
    row.steps_80 = describe(s80);
    row.auc = describe(aucs);
    row.success = describe(scores(runs, &Score::success));
    row.crash = describe(scores(runs, &Score::crash));
    row.battery = describe(scores(runs, &Score::battery));
    t.rows.push_back(std::move(row));
    Runs with_curve;
    for (const Run* r : runs)
      if (!r->curve.empty()) with_curve.push_back(r);
    if (with_curve.empty()) continue;
    LearningCurves c;
    c.method = m;
    c.success = bands(with_curve, false);
    c.battery = bands(with_curve, true);
    for (const Run* r : with_curve) {
      RunCurve rc;
      rc.id = r->id;
      rc.seed = r->rid.seed;
      for (const auto& p : r->curve) {
        rc.steps.push_back(p.step);
        rc.success.push_back(100.0 * p.success_rate);
        rc.battery.push_back(p.battery_used);
      }
      c.runs.push_back(std::move(rc));
    }
    t.curves.push_back(std::move(c));
  }
  return t;
}

std::vector<RunRow> fill_runs(const Study& study) {
  std::vector<RunRow> rows;
  for (const auto& r : study.runs)
    rows.push_back({r.id, r.group(), r.rid.algo, r.preset, r.method, r.rid.seed, r.eval, r.conditions, r.curve.size()});
  return rows;
}

}  // namespace

CrashTable crash_table(const Study& study) { return fill_crashes(Selection(study)); }

Analysis analyse(const Study& study, ClaimsSection claims, const AnalysisOptions& options) {
  const Selection sel(study);
  Analysis a;
  a.overview = fill_overview(sel);
  a.claims = std::move(claims);
  a.per_seed = fill_per_seed(sel);
  a.statistics = fill_statistics(sel, options);
  a.main = fill_main(sel);
  a.ablation = fill_ablation(sel);
  a.robustness = fill_robustness(sel);
  a.efficiency = fill_efficiency(sel);
  a.density = fill_density(sel);
  a.crashes = fill_crashes(sel);
  a.figures = fill_figures(sel);
  a.runs = fill_runs(study);
  a.transfer = transfer_table(study);
  a.future_work = fill_future_work(sel);
  return a;
}

}  // namespace ag::apps::report
