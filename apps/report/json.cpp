// report.json, from the structs of analysis.hpp: the same numbers as
// report.md, unformatted (NaN as null), plus the paper's own numbers.
#include "report/format.hpp"
#include "report/margins.hpp"
#include "report/render.hpp"

#include <cmath>

namespace ag::apps::report {
using format::num;
using nlohmann::json;

namespace {

json to_json(const Stat& s) {
  return {{"n", s.n}, {"mean", num(s.mean)}, {"sd", num(s.sd)}, {"ci95", json::array({num(s.lower), num(s.upper)})}};
}

json seeds_json(const std::set<std::uint64_t>& seeds) {
  return json(std::vector<std::uint64_t>(seeds.begin(), seeds.end()));
}

json interval_json(const Interval& i) { return {{"point", i.point}, {"lower", i.lower}, {"upper", i.upper}}; }

// Runs per side for 80 % power: {"runs": n} or {"more_than": n}, with what
// they would show; null where no power analysis applies.
json runs_json(const RunsNeeded& r) {
  if (r.runs) return {{"runs", *r.runs}, {"per", r.per}, {"to_show", r.to_show}};
  if (r.beyond) return {{"more_than", r.beyond}, {"per", r.per}, {"to_show", r.to_show}};
  return nullptr;
}

json claims_json(const ClaimsSection& section) {
  const ClaimsTable& t = section.table;
  json rows = json::array();
  for (const auto& row : t.rows) {
    json results = json::array();
    for (std::size_t i = 0; i < row.results.size(); ++i) {
      const ClaimResult& r = row.results[i];
      json p = json::array(), pa = json::array(), parts = json::array();
      for (double x : r.p) p.push_back(num(x));
      for (double x : r.p_adjusted) pa.push_back(num(x));
      for (const auto& part : r.parts)
        parts.push_back({{"comparison", part.comparison},
                         {"first", num(part.first)},
                         {"second", num(part.second)},
                         {"first_runs", part.first_runs},
                         {"second_runs", part.second_runs},
                         {"test", part.test},
                         {"p", num(part.p)},
                         {"p_adjusted", num(part.p_adjusted)},
                         {"cohens_d", num(part.cohens_d)},
                         {"verdict", to_string(part.verdict)},
                         {"reason", part.reason},
                         {"runs_for_power", runs_json(part.runs_needed)}});
      json result = {{"view", t.views[i].label},
                     {"verdict", to_string(r.verdict)},
                     {"reason", r.reason},
                     {"measured", r.measured},
                     {"test", r.test},
                     {"p", p},
                     {"p_adjusted", pa},
                     {"parts", parts},
                     {"runs_for_power", runs_json(r.runs_needed)}};
      if (std::isfinite(r.margin))
        result["equivalence"] = {{"margin", r.margin},
                                 {"difference", num(r.difference)},
                                 {"ci90", json::array({num(r.lower), num(r.upper)})},
                                 {"p_tost", num(r.p_equivalence)},
                                 {"p_difference", num(r.p_difference)}};
      results.push_back(std::move(result));
    }
    rows.push_back({{"id", row.claim->id}, {"source", row.claim->source}, {"claim", row.claim->text}, {"results", results}});
  }
  json tally = json::object();
  for (std::size_t i = 0; i < t.views.size(); ++i)
    for (const auto verdict : kVerdicts) tally[t.views[i].label][to_string(verdict)] = t.tally[i][static_cast<std::size_t>(verdict)];
  json views = json::array();
  for (const auto& v : t.views) views.push_back({{"label", v.label}, {"preset", v.preset}});
  json j = {{"views", views}, {"rows", rows}, {"tally", tally}};
  j["compare"] = section.compare_root ? json{{"root", *section.compare_root}, {"name", section.compare_name}}
                                      : json(nullptr);
  j["name"] = section.name;
  json margins = json::array();
  for (const auto& m : margins::kMargins)
    margins.push_back({{"metric", to_string(m.metric)}, {"margin", m.value}, {"relative", m.relative}});
  j["rules"] = {{"alpha", margins::kAlpha}, {"power", margins::kPower}, {"margins", margins}};
  return j;
}

json per_seed_json(const PerSeedTable& t) {
  json methods = json::object();
  for (const auto& c : t.columns) {
    json per_seed = json::object();
    for (const auto& [seed, s] : c.runs)
      per_seed[std::to_string(seed)] = {
          {"success", s.success}, {"crash", s.crash}, {"out_of_bounds", s.out_of_bounds}, {"battery", s.battery}};
    methods[c.method.key] = {{"per_seed", per_seed},
                             {"success", to_json(c.success)},
                             {"crash", to_json(c.crash)},
                             {"out_of_bounds", to_json(c.out_of_bounds)},
                             {"battery", to_json(c.battery)}};
  }
  return {{"seeds", seeds_json(t.seeds)}, {"methods", methods}};
}

json anova_json(const Anova& a) {
  std::string used;
  for (const auto& l : a.labels) used += (used.empty() ? "" : ", ") + l;
  json j = {{"methods", used}};
  switch (a.state) {
    case Anova::State::too_few_groups: j["undefined"] = "fewer than two groups"; break;
    case Anova::State::undefined: j["undefined"] = a.undefined; break;
    case Anova::State::computed:
      j["f"] = a.f;
      j["df_between"] = a.df_between;
      j["df_within"] = a.df_within;
      j["p"] = a.p;
      break;
  }
  return j;
}

json statistics_json(const StatisticsTable& t) {
  json j = json::object();
  json pairs = json::array();
  for (const auto& p : t.pairs)
    pairs.push_back({{"first", p.first.key},
                     {"second", p.second.key},
                     {"delta_success", num(p.delta)},
                     {"student", {{"t", num(p.t)}, {"df", num(p.df)}, {"p", num(p.p)}}},
                     {"welch", {{"t", num(p.welch_t)}, {"df", num(p.welch_df)}, {"p", num(p.welch_p)}}},
                     {"p_bonferroni", num(p.p_bonferroni)},
                     {"p_holm", num(p.p_holm)},
                     {"exact_p", num(p.exact_p)},
                     {"cohens_d", num(p.d)},
                     {"effect", p.effect},
                     {"undefined", p.undefined}});
  j["pairs"] = pairs;
  j["comparisons"] = t.corrected;
  if (t.anova_by_preset) {
    json by_preset = json::object();
    for (const auto& [preset, a] : t.anova_paper) by_preset[preset] = anova_json(a);
    j["anova_paper_methods_by_preset"] = by_preset;
  } else {
    j["anova_paper_methods"] = anova_json(t.anova_paper.front().second);
  }
  j["anova_all"] = anova_json(t.anova_all);
  json iqm = json::object(), poi = json::object();
  for (const auto& r : t.iqm) {
    iqm[r.method.key] = interval_json(r.iqm);
    for (std::size_t k = 0; k < r.improvement.size(); ++k)
      if (r.improvement[k]) poi[t.sac_columns[k].key + ">" + r.method.key] = interval_json(*r.improvement[k]);
  }
  j["iqm"] = iqm;
  j["probability_of_improvement"] = poi;
  j["bootstrap"] = {{"resamples", t.resamples}, {"seed", t.seed}};
  return j;
}

json main_json(const MainTable& t) {
  json methods = json::object();
  for (const auto& r : t.rows)
    methods[r.method.key] = {{"success", to_json(r.success)},
                             {"crash", to_json(r.crash)},
                             {"out_of_bounds", to_json(r.out_of_bounds)},
                             {"battery", to_json(r.battery)},
                             {"return", to_json(r.ret)}};
  return {{"methods", methods}};
}

// Tables 8 and 9: the block itself with one SAC method, else {"methods": {key: block}}.
template <class Blocks, class Block>
json per_method(const Blocks& blocks, Block block) {
  if (blocks.size() == 1) return block(blocks.front());
  json j;
  for (const auto& b : blocks) j["methods"][b.sac.key] = block(b);
  return j;
}

json ablation_json(const AblationTable& t) {
  return per_method(t.blocks, [](const AblationBlock& b) {
    json modes = json::object();
    for (const auto& r : b.rows)
      modes[r.mode] = {{"success", to_json(r.success)},         {"crash", to_json(r.crash)},
                       {"out_of_bounds", to_json(r.out_of_bounds)}, {"battery", to_json(r.battery)},
                       {"delta_success", num(r.delta_success)}, {"delta_battery", num(r.delta_battery)},
                       {"welch_p_success", num(r.p_success)},   {"welch_p_battery", num(r.p_battery)}};
    return json{{"modes", modes}};
  });
}

json robustness_json(const RobustnessTable& t) {
  return per_method(t.blocks, [](const RobustnessBlock& b) {
    json conds = json::object();
    for (const auto& r : b.rows)
      conds[r.condition.name] = {
          {"noise", r.condition.noise},
          {"wind", r.condition.wind},
          {"retrained",
           {{"success", to_json(r.retrained_success)},
            {"crash", to_json(r.retrained_crash)},
            {"out_of_bounds", to_json(r.retrained_out_of_bounds)},
            {"battery", to_json(r.retrained_battery)},
            {"drop", num(r.retrained_drop)}}},
          {"not_retrained",
           {{"success", to_json(r.not_retrained_success)},
            {"crash", to_json(r.not_retrained_crash)},
            {"out_of_bounds", to_json(r.not_retrained_out_of_bounds)},
            {"battery", to_json(r.not_retrained_battery)},
            {"drop", num(r.not_retrained_drop)}}}};
    return json{{"seeds", seeds_json(b.seeds)}, {"conditions", conds}};
  });
}

json efficiency_json(const SampleEfficiencyTable& t) {
  json algos = json::object();
  for (const auto& e : t.rows) {
    json per_run = json::object();
    for (const auto& [id, r] : e.per_run)
      per_run[id] = {{"steps_to_50", r.steps_to_50 ? json(*r.steps_to_50) : json(nullptr)},
                     {"auc", r.auc ? json(*r.auc) : json(nullptr)}};
    algos[e.method.key] = {{"runs", e.runs},
                           {"reached", e.reached},
                           {"steps_to_50", to_json(e.steps)},
                           {"auc", to_json(e.auc)},
                           {"per_run", per_run},
                           {"relative_to_dqn", num(e.relative)}};
  }
  return {{"algos", algos}};
}

json density_json(const DensityTable& t) {
  json algos = json::object();
  for (const auto& c : t.columns)
    for (const auto& [k, s] : c.success)
      algos[c.method.key][std::to_string(k)] = {
          {"success", to_json(s)}, {"crash", to_json(c.crash.at(k))}, {"out_of_bounds", to_json(c.out_of_bounds.at(k))}};
  return {{"seeds", seeds_json(t.seeds)}, {"algos", algos}};
}

json runs_json(const std::vector<RunRow>& runs) {
  json out = json::array();
  for (const auto& r : runs) {
    json conds = json::object();
    for (const auto& [c, s] : r.conditions)
      conds[c] = {{"success", s.success}, {"crash", s.crash},   {"out_of_bounds", s.out_of_bounds},
                  {"battery", s.battery}, {"return", s.ret}, {"episodes", s.episodes}};
    out.push_back({{"id", r.id},
                   {"group", r.group},
                   {"algo", r.algo},
                   {"preset", r.preset},
                   {"method", r.method},
                   {"seed", r.seed},
                   {"episodes", r.eval.episodes},
                   {"success", r.eval.success},
                   {"crash", r.eval.crash},
                   {"out_of_bounds", r.eval.out_of_bounds},
                   {"battery", r.eval.battery},
                   {"return", r.eval.ret},
                   {"curve_points", r.curve_points},
                   {"conditions", conds}});
  }
  return out;
}

// The paper's numbers as paper.hpp holds them, so that report.json alone
// sets each measured value beside the claimed one.
json paper_json() {
  json j;
  for (const auto& [m, per] : paper::kTable5PerSeed)
    for (const auto& [seed, v] : per) j["table5"][m][std::to_string(seed)] = {{"success", v.first}, {"battery", v.second}};
  for (const auto& [m, c] : paper::kTable7)
    j["table7"][m] = {{"success", {c.success.mean, c.success.sd}}, {"battery", {c.battery.mean, c.battery.sd}},
                      {"return", {c.ret.mean, c.ret.sd}}};
  for (const auto& [pair, c] : paper::kTable6)
    j["table6"][pair.first + "-" + pair.second] = {{"delta", c.delta}, {"t", c.t}, {"cohens_d", c.d}, {"p", c.p}};
  j["table6"]["anova_f"] = paper::kAnovaF;
  j["table6"]["corrected_pairs"] = paper::kPaperPairs;
  for (const auto& [m, c] : paper::kTable8)
    j["table8"][m] = {{"success", {c.success.mean, c.success.sd}}, {"battery", {c.battery.mean, c.battery.sd}},
                      {"delta_success", c.delta_success}, {"delta_battery", c.delta_battery}, {"p", c.p}};
  for (const auto& [m, c] : paper::kTable9)
    j["table9"][m] = {{"success", {c.success.mean, c.success.sd}}, {"battery", c.battery}, {"drop", c.drop}};
  for (const auto& [m, c] : paper::kTable10)
    j["table10"][m] = {{"steps_to_50", c.steps}, {"auc", c.auc}, {"relative_to_dqn", c.relative}};
  for (const auto& [m, per] : paper::kDensity)
    for (const auto& [k, v] : per) j["density"][m][std::to_string(k)] = v;
  return j;
}

json crashes_json(const CrashTable& t) {
  json methods = json::array();
  for (const auto& m : t.methods) {
    json categories = json::object();
    for (const auto& [c, n] : m.categories) categories[std::string(to_string(c))] = n;
    methods.push_back({{"method", m.method.key},
                       {"episodes", m.episodes},
                       {"crashes", m.crashes},
                       {"recorded", m.recorded},
                       {"categories", categories},
                       {"median_contact_speed", num(m.median_speed)}});
  }
  json rows = json::array();
  for (const auto& r : t.rows) {
    const CrashAnalysis& c = r.crash;
    rows.push_back({{"method", r.method_key},
                    {"run", r.run_id},
                    {"episode", r.episode},
                    {"hit", std::string(to_string(c.kind))},
                    {"obstacle", c.obstacle},
                    {"contact_speed", num(c.contact_speed)},
                    {"velocity_elevation_deg", num(c.velocity_elevation_deg)},
                    {"contact_elevation_deg", num(c.contact_elevation_deg)},
                    {"closest_ray_m", num(c.closest_ray_m)},
                    {"warning_m", num(c.warning_m)},
                    {"warning_margin_m", num(c.warning_margin_m)},
                    {"reads", c.reads},
                    {"ever_read", c.ever_read},
                    {"in_plane", c.in_plane},
                    {"window", c.window_size},
                    {"category", std::string(to_string(c.category))}});
  }
  return {{"window", kCrashWindow}, {"brake_deceleration", kBrakeDeceleration}, {"methods", methods}, {"rows", rows}};
}

}  // namespace

json report_json(const Analysis& a, const std::vector<Figure>& figures) {
  const Overview& o = a.overview;
  json j = json::object();
  std::vector<std::string> missing;
  for (const auto& r : o.missing) missing.push_back(r.str());
  j["missing"] = missing;
  j["plan_seeds"] = seeds_json(o.plan_seeds);
  j["incomplete"] = o.incomplete;
  json ignored = json::array();
  for (const auto& i : o.ignored) ignored.push_back({{"id", i.id}, {"reason", i.reason}});
  j["ignored"] = ignored;
  j["claims"] = claims_json(a.claims);
  j["table5"] = per_seed_json(a.per_seed);
  j["table6"] = statistics_json(a.statistics);
  j["table7"] = main_json(a.main);
  j["table8"] = ablation_json(a.ablation);
  j["table9"] = robustness_json(a.robustness);
  j["table10"] = efficiency_json(a.efficiency);
  j["density"] = density_json(a.density);
  if (a.crashes.any()) j["crashes"] = crashes_json(a.crashes);
  json list = json::array();
  for (const auto& f : figures)
    list.push_back({{"name", f.name}, {"png", "figures/" + f.name + ".png"}, {"script", "figures/" + f.name + ".gp"}});
  j["figures"] = list;
  j["runs"] = runs_json(a.runs);
  if (a.transfer) j["transfer"] = transfer_json(*a.transfer);
  if (a.future_work) {
    json rows = json::array();
    for (const auto& r : a.future_work->rows)
      rows.push_back({{"method", r.method.key},         {"label", r.method.label},   {"runs", r.runs},
                      {"reached_50", r.reached_50},      {"reached_80", r.reached_80}, {"steps_to_50", to_json(r.steps_50)},
                      {"steps_to_80", to_json(r.steps_80)}, {"auc", to_json(r.auc)},   {"success", to_json(r.success)},
                      {"crash", to_json(r.crash)},       {"battery", to_json(r.battery)}});
    j["sample_efficiency"] = {{"seeds", seeds_json(a.future_work->seeds)}, {"methods", rows}};
  }
  j["paper"] = paper_json();
  return j;
}

}  // namespace ag::apps::report
