// report.md, claims.md and the terminal summary, from the structs of
// analysis.hpp: one function per section, in the report's order. Every
// number here is formatted, none computed.
#include "report/format.hpp"
#include "report/margins.hpp"
#include "report/render.hpp"

#include <map>

namespace ag::apps::report {
using namespace format;

namespace {

// "23 (equivalence)", "> 10000 (the difference)", or a dash.
std::string runs_cell(const RunsNeeded& r) {
  const std::string per = r.per.empty() ? "" : " " + r.per;
  if (r.runs) return std::to_string(*r.runs) + per + " (" + r.to_show + ")";
  if (r.beyond) return "> " + std::to_string(r.beyond) + per + " (" + r.to_show + ")";
  return kDash;
}

// Every cell of the claims table goes through this: a '|' in its words would split it.
std::string cell(const std::string& s) {
  std::string out;
  for (char ch : s) out += ch == '|' ? std::string("\\|") : std::string(1, ch);
  return out;
}

class Markdown {
 public:
  explicit Markdown(const Analysis& a) : a_(a) {}

  std::string str(const std::vector<Figure>& figs) {
    overview();
    claims();
    // A study of transfer runs alone has none for the paper's tables.
    const bool transfer_only = a_.overview.per_group.size() == 1 && a_.overview.per_group.count("transfer") == 1;
    const bool future_only =
        a_.overview.per_group.size() == 1 && a_.overview.per_group.count("sample_efficiency") == 1;
    if (!transfer_only && !future_only) {
      per_seed();
      statistics();
      main_table();
      ablation();
      robustness();
      efficiency();
      density();
      crashes();
    }
    if (a_.transfer) md_ += transfer_markdown(*a_.transfer);
    if (a_.future_work) future_work(*a_.future_work);
    figures(figs);
    runs();
    return md_;
  }

 private:
  void note(const std::string& text) { md_ += "\n" + text + "\n"; }

  // ---- what was found and what is missing
  void overview() {
    const Overview& o = a_.overview;
    md_ += "# Study report\n\n";
    md_ += "Every number below is computed from the run directories found under the study root. The unit of "
           "replication is the run: each run's evaluation episodes are averaged into one score (success %, "
           "battery %, return) and every statistic is over runs (seeds), never over episodes. Cells read "
           "`measured (paper)`; the paper's values are the claims of its Tables 5-10. A dash means no run could "
           "fill the cell.\n\n";
    std::string found;
    for (const auto& [g, n] : o.per_group) found += (found.empty() ? "" : ", ") + g + " " + std::to_string(n);
    md_ += "Complete runs: " + std::to_string(o.complete) + " (" + found + ").\n";
    if (o.missing.empty()) {
      md_ += "\nMissing runs: none (the full study plan of experiments.hpp for seeds " + seeds_text(o.plan_seeds) +
             ").\n";
    } else {
      std::map<std::string, std::vector<std::string>> by_group;  // by the group's name
      for (const auto& r : o.missing) by_group[std::string(to_string(r.group))].push_back(r.name());
      md_ += "\nMissing runs (the study plan of experiments.hpp for seeds " + seeds_text(o.plan_seeds) + "): " +
             std::to_string(o.missing.size()) + ".\n\n";
      for (const auto& [g, names] : by_group) {
        std::string list;
        for (const auto& n : names) list += (list.empty() ? "" : ", ") + n;
        md_ += "- " + g + " (" + std::to_string(names.size()) + "): " + list + "\n";
      }
    }
    if (!o.incomplete.empty()) {
      std::string list;
      for (const auto& id : o.incomplete) list += (list.empty() ? "" : ", ") + id;
      md_ += "\nIncomplete runs (a config.json but no COMPLETE file; not used): " + list + "\n";
    }
    if (!o.ignored.empty()) {
      md_ += "\nIgnored complete directories:\n\n";
      for (const auto& i : o.ignored) md_ += "- " + i.id + ": " + i.reason + "\n";
    }
  }

  // ---- the claims table
  void claims() {
    md_ += "\n## The paper's claims\n\n";
    md_ += "Each claim of the paper beside what this study measured, the test, its p-value (Holm- or "
           "Bonferroni-adjusted over the claim's comparisons where it has several) and a verdict that says only "
           "what the test shows: **reproduced** (a claimed value shown equivalent within its margin by TOST, or a "
           "claimed difference or direction shown significant that way), **not reproduced** (a value shown to "
           "differ, an effect shown below its bound, a comparison of the claim reversed), **reversed** (every "
           "comparison significant the other way), **inconclusive** (neither shown; the runs per side that would "
           "give the test 80 % power at the measured effect and spread are given) or **untestable** (the study "
           "lacks what the test needs). docs/statistics.md (\"Verdicts\") gives the rules with a worked example "
           "each.";
    if (a_.claims.compare_root)
      md_ += " The columns of the compared study (" + *a_.claims.compare_root +
             ", relative to this study's root) come from its own runs.";
    std::string margins;
    for (const auto& m : margins::kMargins)
      margins += (margins.empty() ? "" : ", ") + std::string(to_string(m.metric)) + " ±" +
                 (m.relative ? printf_string("%.0f", 100 * m.value) + " % of the claimed value"
                             : printf_string("%g", m.value) + (m.metric == Metric::auc ? "" : " pp"));
    md_ += "\n\nEquivalence margins (apps/report/margins.hpp, fixed before the held-out study): " + margins +
           "; alpha = " + printf_string("%g", margins::kAlpha) + " for every test.";
    const ClaimsTable& t = a_.claims.table;
    std::string md = "| Claim (where) |";
    std::string rule = "| --- |";
    for (const auto& v : t.views) {
      md += " measured " + v.label + " | test, p " + v.label + " | verdict " + v.label + " | runs for 80 % power " +
            v.label + " |";
      rule += " --- | --- | --- | --- |";
    }
    md += "\n" + rule + "\n";
    for (const auto& row : t.rows) {
      md += "| " + cell(row.claim->text) + " (" + row.claim->source + ") |";
      for (const auto& r : row.results) {
        const std::string verdict = std::string("**") + to_string(r.verdict) + "**";
        md.append(" ").append(cell(r.measured)).append(" | ").append(cell(r.test)).append(" | ").append(verdict);
        if (!r.reason.empty()) md.append(": ").append(cell(r.reason));
        md.append(" | ").append(runs_cell(r.runs_needed)).append(" |");
      }
      md += "\n";
    }
    std::string counts;
    for (std::size_t i = 0; i < t.views.size(); ++i) {
      std::string line;
      for (const auto verdict : kVerdicts)
        line += (line.empty() ? "" : ", ") + std::to_string(t.tally[i][static_cast<std::size_t>(verdict)]) + " " +
                to_string(verdict);
      counts += "- " + t.views[i].label + ": " + line + "\n";
    }
    md_ += "\n\n" + md + "\n" + counts;
  }

  // ---- Table 5
  void per_seed() {
    const PerSeedTable& t = a_.per_seed;
    md_ += "\n## Table 5: per-seed evaluation (main)\n\n";
    std::vector<std::string> header = {"Seed"};
    for (const auto& c : t.columns) {
      header.push_back(c.method.label + " SR %");
      header.push_back(c.method.label + " Crash %");
      header.push_back(c.method.label + " OOB %");
      header.push_back(c.method.label + " Bat %");
    }
    MarkdownTable table(header);
    for (auto seed : t.rows) {
      std::vector<std::string> row = {std::to_string(seed)};
      for (const auto& c : t.columns) {
        std::string sr = kDash, crash = kDash, oob = kDash, bat = kDash, psr, pbat;
        if (const auto it = c.runs.find(seed); it != c.runs.end()) {
          sr = f1(it->second.success);
          crash = f1(it->second.crash);
          oob = f1(it->second.out_of_bounds);
          bat = f1(it->second.battery);
        }
        if (const auto it = c.paper_per_seed.find(seed); it != c.paper_per_seed.end()) {
          psr = f1(it->second.first);
          pbat = f1(it->second.second);
        }
        row.push_back(with_paper(sr, psr));
        row.push_back(crash);
        row.push_back(oob);
        row.push_back(with_paper(bat, pbat));
      }
      table.row(row);
    }
    std::vector<std::string> mean_row = {"Mean ± sd"};
    for (const auto& c : t.columns) {
      mean_row.push_back(with_paper(pm(c.success), c.paper_success ? pm(*c.paper_success) : ""));
      mean_row.push_back(pm(c.crash));
      mean_row.push_back(pm(c.out_of_bounds));
      mean_row.push_back(with_paper(pm(c.battery), c.paper_battery ? pm(*c.paper_battery) : ""));
    }
    table.row(mean_row);
    md_ += table.str();
    note("SR: success; Crash: episodes ended by a collision; OOB: episodes ended by leaving the arena (the rest "
         "ran out of battery or of steps); each the share of the run's evaluation episodes. Seeds of the paper "
         "without a run of ours show a dash; the paper's Table 5 has no TD3 or A*+P columns and no crash figures.");
  }

  // ---- Table 6
  void anova_line(const Anova& a) {
    std::string used;
    for (const auto& l : a.labels) used += (used.empty() ? "" : ", ") + l;
    switch (a.state) {
      case Anova::State::too_few_groups:
        md_ += "- ANOVA (" + a.title + "): fewer than two groups with two or more runs.\n";
        return;
      case Anova::State::undefined:
        md_ += "- ANOVA (" + a.title + ": " + used + "): undefined: " + a.undefined + "\n";
        return;
      case Anova::State::computed:
        md_ += "- ANOVA (" + a.title + ": " + used + "): F(" + printf_string("%.0f", a.df_between) + ", " +
               printf_string("%.0f", a.df_within) + ") = " + printf_string("%.2f", a.f) + ", p = " + p_text(a.p) +
               (a.paper_methods ? " (paper: F = " + printf_string("%.2f", paper::kAnovaF) + ", p < 0.001)"
                                : std::string()) +
               "\n";
        return;
    }
  }

  void statistics() {
    const StatisticsTable& t = a_.statistics;
    md_ += "\n## Table 6: pairwise comparisons of success (main)\n\n";
    MarkdownTable table({"Comparison", "Δ SR (pp)", "Student t (df)", "p", "Welch t", "Welch df", "Welch p",
                         "p Bonferroni", "p Holm", "exact p", "Cohen's d", "Effect", "Paper (Δ, t, p, d)"});
    for (const auto& p : t.pairs) {
      std::string paper_cell;
      if (p.paper)
        paper_cell = f1(p.paper->delta) + ", " + f3(p.paper->t) + ", " + p.paper->p + ", " + f3(p.paper->d);
      const std::string und = p.undefined.empty() ? "" : "undefined¹";
      table.row({p.first.label + " vs " + p.second.label, signed1(p.delta),
                 p.undefined.empty() ? f3(p.t) + " (" + printf_string("%.0f", p.df) + ")" : und, p_text(p.p),
                 f3(p.welch_t), std::isfinite(p.welch_df) ? printf_string("%.2f", p.welch_df) : kDash,
                 p_text(p.welch_p), p_text(p.p_bonferroni), p_text(p.p_holm), p_text(p.exact_p), f3(p.d),
                 p.effect.empty() ? kDash : p.effect, paper_cell.empty() ? kDash : paper_cell});
    }
    if (t.pairs.empty()) {
      md_ += "No comparison: fewer than two methods have two or more main runs.\n";
    } else {
      md_ += table.str();
      const std::string m = std::to_string(t.corrected);
      std::string floor;
      if (t.rank_floor)
        floor = " With " + std::to_string(t.rank_floor->n) + " runs against " + std::to_string(t.rank_floor->n) +
                " an exact rank test cannot give a two-sided p below 2/" +
                printf_string("%.0f", t.rank_floor->splits) + " = " + printf_string("%.4f", 2 / t.rank_floor->splits) +
                ": p-values far below that rest on the t-test's normality assumption.";
      note((t.corrected == 0 ? std::string("No pair has a defined test, so nothing is corrected.")
                             : "Bonferroni and Holm adjust the Student p-values over all " + m +
                                   " pairs compared here (alpha = 0.05, Bonferroni threshold 0.05/" + m + " = " +
                                   printf_string("%.4f", 0.05 / static_cast<double>(t.corrected)) + ").") +
           " The paper corrected over its " + std::to_string(paper::kPaperPairs) +
           " pairs of learned agents only (alpha = 0.0167), although A*+P was also compared." + floor +
           " Exact p: the two-sided exact permutation test over every split of the two methods' runs, which "
           "assumes no distribution; where a method's runs all scored the same (A*+P's 100 %), the t-tests' p "
           "rest on one side's spread alone, and the claims table uses the exact test.");
      // One line per distinct reason, naming its pairs.
      std::map<std::string, std::string> pairs_by_reason;
      for (const auto& p : t.pairs)
        if (!p.undefined.empty()) {
          auto& list = pairs_by_reason[p.undefined];
          list += (list.empty() ? "" : ", ") + p.first.label + " vs " + p.second.label;
        }
      for (const auto& [reason, list] : pairs_by_reason) md_ += "\n¹ " + list + ": " + reason + "\n";
    }
    if (!t.too_few.empty()) {
      std::string list;
      for (const auto& n : t.too_few) list += (list.empty() ? "" : ", ") + n;
      note("Left out of the tests (a single run, no variance): " + list + ".");
    }
    md_ += "\n";
    for (const auto& [preset, a] : t.anova_paper) anova_line(a);
    anova_line(t.anova_all);

    md_ += "\nInterval estimates (rliable): interquartile mean of the per-run success with a percentile bootstrap "
           "95% CI over runs (" +
           std::to_string(t.resamples) + " resamples, seeded), and the probability of improvement.\n\n";
    std::vector<std::string> header = {"Method", "runs", "IQM SR %", "95% CI"};
    for (const auto& sac : t.sac_columns) {
      header.push_back("P(" + sac.label + " > method)");
      header.push_back("95% CI of P");
    }
    if (t.sac_columns.empty()) {
      header.push_back("P(SAC > method)");
      header.push_back("95% CI of P");
    }
    MarkdownTable iqm(header);
    for (const auto& r : t.iqm) {
      std::vector<std::string> row = {r.method.label, std::to_string(r.runs), f1(r.iqm.point),
                                      interval(f1(r.iqm.lower), f1(r.iqm.upper))};
      for (const auto& p : r.improvement) {
        if (!p) {  // SAC against itself
          row.push_back(kDash);
          row.push_back(kDash);
          continue;
        }
        row.push_back(printf_string("%.2f", p->point));
        row.push_back(interval(printf_string("%.2f", p->lower), printf_string("%.2f", p->upper)));
      }
      if (r.improvement.empty()) {  // no SAC method: the one column pair stays empty
        row.push_back(kDash);
        row.push_back(kDash);
      }
      iqm.row(row);
    }
    if (!iqm.empty()) {
      md_ += iqm.str();
      note("With few runs the bootstrap distribution has few atoms; for fully separated samples P(X > Y) is 1 in "
           "every resample and its interval is [1, 1] (the samples are separated, not the probability certain).");
    }
  }

  // ---- Table 7
  void main_table() {
    md_ += "\n## Table 7: all methods (main)\n\n";
    MarkdownTable table({"Method", "Type", "runs", "SR %", "95% CI of SR", "Crash %", "OOB %", "Battery %", "Return"});
    for (const auto& r : a_.main.rows) {
      table.row({r.method.label, r.type, std::to_string(r.runs),
                 with_paper(pm(r.success), r.paper ? pm(r.paper->success) : ""),
                 r.success.n >= 2 ? interval(f1(r.success.lower), f1(r.success.upper)) : kDash, pm(r.crash),
                 pm(r.out_of_bounds), with_paper(pm(r.battery), r.paper ? pm(r.paper->battery) : ""),
                 with_paper(pm(r.ret), r.paper ? pm(r.paper->ret) : "")});
    }
    md_ += table.str();
    note("Battery % is the battery used, averaged over all evaluation episodes of a run (successful or not). Crash % "
         "and OOB % are the shares of a run's evaluation episodes ended by a collision and by leaving the arena "
         "(mean ± sd over runs); the paper gives neither. The paper's A*+PID row is our A*+P (A* with a "
         "proportional velocity controller).");
  }

  // ---- Table 8
  void ablation() {
    md_ += "\n## Table 8: reward ablation (SAC)\n\n";
    const auto& blocks = a_.ablation.blocks;
    for (const auto& b : blocks) {
      if (blocks.size() > 1) md_ += "### " + b.sac.label + "\n\n";
      MarkdownTable table({"Reward mode", "runs", "SR %", "Crash %", "OOB %", "Battery %", "Δ SR vs full (pp)",
                           "Δ Bat vs full (pp)", "Welch p (SR)", "Welch p (Bat)"});
      for (const auto& r : b.rows) {
        const auto& c = r.paper;
        const bool is_full = r.mode == "full";
        table.row({r.mode + (is_full ? " (= main " + b.sac.label + ")" : ""), std::to_string(r.runs),
                   with_paper(pm(r.success), pm(c.success)), pm(r.crash), pm(r.out_of_bounds),
                   with_paper(pm(r.battery), pm(c.battery)),
                   is_full ? kDash : with_paper(signed1(r.delta_success), signed1(c.delta_success)),
                   is_full ? kDash : with_paper(signed1(r.delta_battery), signed1(c.delta_battery)),
                   is_full ? kDash : with_paper(p_text(r.p_success), std::string("p ") + c.p),
                   is_full ? kDash : p_text(r.p_battery)});
      }
      md_ += table.str();
      if (blocks.size() > 1) md_ += "\n";
    }
    note("Full = the main SAC runs (all their seeds). Welch's t-test of each mode against full; a dash for p means "
         "fewer than two runs on a side or zero variance in both.");
  }

  // ---- Table 9
  void robustness() {
    md_ += "\n## Table 9: robustness of SAC\n\n";
    const auto& blocks = a_.robustness.blocks;
    std::string seeds_line;
    for (const auto& b : blocks) {
      if (blocks.size() > 1) md_ += "### " + b.sac.label + "\n\n";
      seeds_line += (seeds_line.empty() ? "" : "; ") + (blocks.size() > 1 ? b.sac.label + ": " : std::string()) +
                    seeds_text(b.seeds);
      MarkdownTable table({"Condition", "σ noise", "σ wind", "retrained SR %", "retrained Crash %",
                           "retrained OOB %", "retrained Bat %", "retrained drop (pp)", "not retrained SR %",
                           "not retrained Crash %", "not retrained OOB %", "not retrained Bat %",
                           "not retrained drop (pp)"});
      for (const auto& r : b.rows) {
        const auto& claim = r.paper;
        const bool is_clean = r.condition.name == "clean";
        table.row({r.condition.name, printf_string("%.2f", r.condition.noise), printf_string("%.2f", r.condition.wind),
                   with_paper(pm(r.retrained_success), pm(claim.success)), pm(r.retrained_crash),
                   pm(r.retrained_out_of_bounds), with_paper(pm(r.retrained_battery), f1(claim.battery)),
                   is_clean ? kDash : with_paper(signed1(r.retrained_drop), signed1(claim.drop)),
                   with_paper(pm(r.not_retrained_success), pm(claim.success)), pm(r.not_retrained_crash),
                   pm(r.not_retrained_out_of_bounds), with_paper(pm(r.not_retrained_battery), f1(claim.battery)),
                   is_clean ? kDash : with_paper(signed1(r.not_retrained_drop), signed1(claim.drop))});
      }
      md_ += table.str();
      if (blocks.size() > 1) md_ += "\n";
    }
    note("Seeds: " + seeds_line +
         " (those of the robustness runs; all main SAC seeds if there are none). Retrained: SAC trained and "
         "evaluated under the condition (robustness/ runs; clean = the main SAC runs of these seeds). Not "
         "retrained: the clean-trained main SAC runs of these seeds evaluated under the condition (their "
         "eval_<condition>.json). Drop = condition mean − clean mean. The paper gives one value per condition "
         "(it says \"without retraining\" in its abstract), shown beside both.");
  }

  // ---- Table 10
  void efficiency() {
    md_ += "\n## Table 10: sample efficiency (main learning curves)\n\n";
    MarkdownTable table({"Algorithm", "runs with a curve", "reached 50%", "steps to 50% SR", "AUC (normalised)",
                         "relative efficiency vs DQN"});
    for (const auto& e : a_.efficiency.rows) {
      const auto& claim = e.paper;
      table.row({e.method.label, std::to_string(e.runs), std::to_string(e.reached) + " of " + std::to_string(e.runs),
                 with_paper(e.reached == 0 ? std::string(e.runs ? "not reached" : kDash) : pm(e.steps, steps_text),
                            claim ? steps_text(claim->steps) : ""),
                 with_paper(pm(e.auc, f3), claim ? f3(claim->auc) : ""),
                 e.method.algo == "dqn"
                     ? kDash
                     : with_paper(std::isfinite(e.relative) ? printf_string("%.2f×", e.relative) : std::string(kDash),
                                  claim ? printf_string("%.2f×", claim->relative) : "")});
    }
    md_ += table.str();
    note("Steps to 50%: per run, the first learning-curve point with success_rate ≥ 0.5, linearly interpolated "
         "with the point before it; the mean (± sd) is over the runs that reached it. AUC: per run, the trapezoid "
         "area under success_rate (0-1) against training steps divided by the last step; mean ± sd over runs. "
         "Relative efficiency = DQN's mean steps to 50% / the algorithm's (> 1: faster than DQN); a dash when "
         "either never reached 50%.");
  }

  // ---- the sample_efficiency group
  void future_work(const FutureWorkTable& t) {
    md_ += "\n## Sample efficiency: the paper's future work (REDQ and CrossQ against SAC)\n\n";
    std::string seeds;
    for (const auto s : t.seeds) seeds += (seeds.empty() ? "" : ", ") + std::to_string(s);
    note("The sample_efficiency group's runs (seeds " + seeds +
         "): each algorithm trained on the 8-obstacle task for the same budget, a learning-curve point every "
         "eval_every steps, then the final 40-episode evaluation. The claims table tests the future-work claims "
         "on these runs.\n");
    MarkdownTable table({"Algorithm", "runs", "reached 50%", "steps to 50% SR", "reached 80%", "steps to 80% SR",
                         "AUC (normalised)", "final success %", "crash %", "battery used %"});
    auto reached = [](std::size_t k, std::size_t n) { return std::to_string(k) + " of " + std::to_string(n); };
    for (const auto& r : t.rows)
      table.row({r.method.label, std::to_string(r.runs), reached(r.reached_50, r.runs),
                 r.reached_50 ? pm(r.steps_50, steps_text) : std::string("not reached"), reached(r.reached_80, r.runs),
                 r.reached_80 ? pm(r.steps_80, steps_text) : std::string("not reached"), pm(r.auc, f3),
                 pm(r.success), pm(r.crash), pm(r.battery)});
    md_ += table.str();
    note("Steps to 50% / 80%: per run, the first learning-curve point with success_rate at or above the threshold, "
         "linearly interpolated with the point before it; mean ± sd over the runs that reached it (a run that never "
         "did is counted in \"reached\", not in the mean). AUC: the trapezoid area under success_rate (0-1) "
         "against steps divided by the last step. Final success, crash and battery: the final evaluation's, mean ± "
         "sd over runs. Figure: sample_efficiency_curves.");
  }

  // ---- density
  void density() {
    const DensityTable& t = a_.density;
    md_ += "\n## Obstacle density (Figure 5b)\n\n";
    std::vector<std::string> header = {"Obstacles"};
    for (const auto& c : t.columns) {
      header.push_back(c.method.label + " SR %");
      header.push_back(c.method.label + " Crash %");
      header.push_back(c.method.label + " OOB %");
    }
    MarkdownTable table(header);
    for (int k : t.levels) {
      std::vector<std::string> row = {std::to_string(k) + (k == 8 ? " (main)" : "")};
      for (const auto& c : t.columns) {
        const auto claimed = c.paper.find(k);
        row.push_back(with_paper(pm(c.success.at(k)), claimed != c.paper.end() ? f1(claimed->second) : ""));
        row.push_back(pm(c.crash.at(k)));
        row.push_back(pm(c.out_of_bounds.at(k)));
      }
      table.row(row);
    }
    md_ += table.str();
    note("Seeds: " + seeds_text(t.seeds) +
         ". 8 obstacles = the main runs of these seeds. The paper states only the 16-obstacle values.");
  }

  // ---- why they crash
  static std::string category_text(CrashCategory c) {
    switch (c) {
      case CrashCategory::seen_in_time: return "read in time";
      case CrashCategory::seen_too_late: return "read too late";
      case CrashCategory::out_of_plane: return "out of the rays' plane";
      case CrashCategory::between_rays: return "between the rays";
      case CrashCategory::floor_ceiling: return "floor or ceiling";
      case CrashCategory::side_wall: return "side wall, unread";
    }
    return "";
  }

  void crashes() {
    const CrashTable& t = a_.crashes;
    if (!t.any()) return;
    md_ += "\n## Why they crash (main runs)\n\n";
    const std::vector<CrashCategory> order = {CrashCategory::seen_in_time, CrashCategory::seen_too_late,
                                              CrashCategory::out_of_plane,
                                              CrashCategory::between_rays, CrashCategory::floor_ceiling,
                                              CrashCategory::side_wall};
    std::vector<std::string> header = {"Algorithm", "evaluation episodes", "crashes", "with a recorded path"};
    for (auto c : order) header.push_back(category_text(c));
    header.push_back("median speed at contact (m/s)");
    MarkdownTable table(header);
    for (const auto& m : t.methods) {
      std::vector<std::string> row = {m.method.label, std::to_string(m.episodes), std::to_string(m.crashes),
                                      std::to_string(m.recorded)};
      for (auto c : order) {
        const auto it = m.categories.find(c);
        row.push_back(std::to_string(it == m.categories.end() ? 0 : it->second));
      }
      row.push_back(f1(m.median_speed));
      table.row(row);
    }
    md_ += table.str();
    note("Crashes: evaluation episodes ended by a collision or by leaving the arena. Only an episode whose path "
         "trajectories.csv holds can be analysed (a run keeps the first few); each is replayed position by "
         "position in the arena of its reset, with the environment's own ray readings, over the last " +
         std::to_string(kCrashWindow) +
         " observations before contact (1 s). The categories, in this order of precedence: *read in time*: a ray "
         "read the obstacle (or side wall) hit at least the braking distance v²/(2 · 2 m/s²) away, v the speed "
         "then; *read too late*: a ray read it, never that far away; *out of the rays' plane*: no ray read it and "
         "its sphere did not cross the horizontal plane of the rays (|z − c_z| < r) at any observation; *between "
         "the rays*: no ray read it although it crossed the plane; *floor or ceiling*: left through z = ±5, at "
         "which no ray points; *side wall, unread*: left through a side wall no ray read (docs/safety.md).");
    if (t.rows.empty()) return;
    md_ += "\n";
    MarkdownTable rows({"Run", "episode", "hit", "centre's elevation at contact (°)", "climb angle (°)",
                        "speed (m/s)", "closest reading (m)", "farthest reading of what was hit (m)",
                        "its margin over the braking distance (m)", "observations reading it",
                        "in the rays' plane (observations)", "ever read", "category"});
    for (const auto& r : t.rows) {
      const CrashAnalysis& c = r.crash;
      std::string hit = "side wall";
      if (c.kind == CrashKind::obstacle) hit = std::string("obstacle ").append(std::to_string(c.obstacle));
      if (c.kind == CrashKind::floor_ceiling) hit = c.contact_elevation_deg > 0 ? "ceiling" : "floor";
      rows.row({r.run_id, std::to_string(r.episode), hit, f1(c.contact_elevation_deg), f1(c.velocity_elevation_deg),
                f1(c.contact_speed), printf_string("%.2f", c.closest_ray_m),
                std::isfinite(c.warning_m) ? printf_string("%.2f", c.warning_m) : std::string(kDash),
                std::isfinite(c.warning_margin_m) ? printf_string("%+.2f", c.warning_margin_m) : std::string(kDash),
                std::to_string(c.reads) + " of " + std::to_string(c.window_size),
                c.kind == CrashKind::obstacle ? std::to_string(c.in_plane) + " of " + std::to_string(c.window_size)
                                              : std::string(kDash),
                c.ever_read ? "yes" : "no", category_text(c.category)});
    }
    md_ += rows.str();
    note("Centre's elevation: of the obstacle's centre seen from the drone at contact (+90: straight above). Climb "
         "angle: of the last step's velocity (+: climbing). Readings in metres (the rays' range is 3 m), over the "
         "last " + std::to_string(kCrashWindow) +
         " observations; ever read: by any ray at any observation of the episode.");
  }

  // ---- figures: the same text whether or not gnuplot drew the PNGs here,
  // so that the report does not depend on the machine.
  void figures(const std::vector<Figure>& figs) {
    md_ += "\n## Figures\n\n";
    for (const auto& f : figs) {
      md_ += "### " + f.caption + "\n\n";
      md_ += "![" + f.name + "](figures/" + f.name + ".png)\n\n";
    }
    if (figs.empty()) md_ += "No figure: no run has the data any figure needs.\n";
    md_ += "Each figure's gnuplot script (.gp) and data (.dat) are in figures/; `gnuplot NAME.gp` run there redraws it.\n";
  }

  // ---- all runs
  void runs() {
    md_ += "\n## Runs\n\n";
    MarkdownTable t({"Run", "algo", "preset", "seed", "episodes", "SR %", "Crash %", "OOB %", "Battery %", "Return"});
    for (const auto& r : a_.runs)
      t.row({r.id, r.algo, r.preset.empty() ? kDash : r.preset, std::to_string(r.seed), std::to_string(r.eval.episodes),
             f1(r.eval.success), f1(r.eval.crash), f1(r.eval.out_of_bounds), f1(r.eval.battery), f1(r.eval.ret)});
    md_ += t.str();
  }

  const Analysis& a_;
  std::string md_;
};

}  // namespace

std::string markdown(const Analysis& a, const std::vector<Figure>& figures) { return Markdown(a).str(figures); }

std::string claims_markdown(const ClaimsTable& t) {
  std::string md = "# The paper's claims, short form\n\nFrom report.md's claims table (the tests, p-values "
                   "and reasons are there).\n\n| Claim |";
  std::string rule = "| --- |";
  for (const auto& v : t.views) {
    md += " " + v.label + " |";
    rule += " --- |";
  }
  md += "\n" + rule + "\n";
  for (const auto& row : t.rows) {
    md += "| " + cell(row.claim->text) + " |";
    for (const auto& r : row.results) {
      md.append(" ").append(std::string("**") + to_string(r.verdict) + "**");
      if (!r.measured.empty() && r.measured != kDash) md.append(": ").append(cell(r.measured));
      md.append(" |");
    }
    md += "\n";
  }
  return md;
}

std::string summary(const MainTable& t) {
  std::string s;
  for (const auto& r : t.rows)
    if (r.runs > 0)
      s += "  " + r.method.label + ": success " + pm(r.success) + " %, crash " + pm(r.crash) + " %, battery " +
           pm(r.battery) + " %, return " +
           pm(r.ret) + " (" + std::to_string(r.runs) + " runs)\n";
  return s;
}

}  // namespace ag::apps::report
