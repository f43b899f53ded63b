// The figures: a gnuplot script and the data files it plots for each, made
// from the structs of analysis.hpp (the tables' own numbers, and the
// figures' data that no table holds), then drawn by gnuplot when it is
// there. The scripts and data do not depend on whether it is.
#include "report/format.hpp"
#include "report/render.hpp"

#include "run_files.hpp"

#include <algorithm>
#include <cerrno>
#include <cstdlib>
#include <fcntl.h>
#include <map>
#include <sstream>
#include <sys/wait.h>
#include <unistd.h>

namespace ag::apps::report {
namespace fs = std::filesystem;

namespace {

std::string gp_quote(const std::string& s) {
  std::string out = "\"";
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    out += c;
  }
  return out + "\"";
}

std::string terminal(const std::string& name, int width, int height) {
  const std::string size = std::to_string(width) + "," + std::to_string(height);
  return "if (strstrt(GPVAL_TERMINALS, \"pngcairo\") > 0) {\n  set terminal pngcairo size " + size +
         " noenhanced font \"Sans,11\"\n} else {\n  set terminal png size " + size + " noenhanced\n}\nset output " +
         gp_quote(name + ".png") + "\n";
}

// One colour per method: the algorithm's colour for its first method in
// the study, a second palette for a second preset.
std::string colour(const Method& m) {
  static const std::map<std::string, const char*> first = {{"sac", "#1f77b4"}, {"td3", "#9467bd"},
                                                           {"ppo", "#2ca02c"}, {"dqn", "#d62728"},
                                                           {"astar", "#4d4d4d"}, {"random", "#bcbd22"},
                                                           {"redq", "#ff7f0e"}, {"crossq", "#8c564b"}};
  static const std::map<std::string, const char*> second = {{"sac", "#17becf"}, {"td3", "#e377c2"},
                                                            {"ppo", "#8c564b"}, {"dqn", "#ff7f0e"}};
  const auto& table = m.rank > 0 && second.count(m.algo) ? second : first;
  const auto it = table.find(m.algo);
  return it == table.end() ? "#000000" : it->second;
}

std::string dat(double v) { return std::isfinite(v) ? fmt(v) : "NaN"; }
// A bar's error: the sd of two or more runs, 0 for one.
double sd_or_zero(const Stat& s) { return s.n >= 2 ? s.sd : 0.0; }

// One row per (SAC method, mode) or (SAC method, condition): "mode" with one SAC method, "tuned: mode" with several.
std::string row_label(std::size_t methods, const Method& m, const std::string& name) {
  return methods > 1 ? (m.preset.empty() ? m.key : m.preset) + ": " + name : name;
}

std::vector<Figure> learning_figures(const std::vector<LearningCurves>& learning, const std::string& prefix = "learning",
                                     const std::string& title = "Learning curves") {
  std::vector<Figure> figs;
  for (bool battery : {false, true}) {
    Figure f;
    f.name = prefix + (battery ? "_battery" : "_success");
    f.caption = battery ? "Battery used (%) at the learning-curve evaluations: one thin line per seed, the mean "
                          "over seeds thick, band ±1 sd clipped to [0, 100]"
                        : "Learning curves: success rate (%) against training steps, one thin line per seed, the "
                          "mean over seeds thick, band ±1 sd clipped to [0, 100]";
    std::string bands, seeds, lines;
    for (const auto& c : learning) {
      const std::string file = f.name + "_" + c.method.key + ".dat";
      const std::string seed_file = f.name + "_" + c.method.key + "_seeds.dat";
      std::string mean = "# step mean sd runs band_low band_high (mean -/+ sd clipped to [0, 100])\n";
      for (const auto& b : battery ? c.battery : c.success)
        mean += fmt(b.step) + " " + fmt(b.mean) + " " + fmt(b.sd) + " " + std::to_string(b.runs) + " " + fmt(b.low) +
                " " + fmt(b.high) + "\n";
      std::string per_seed = "# step value seed; one block per run\n";
      for (const auto& r : c.runs) {
        per_seed += "# " + r.id + "\n";
        const auto& values = battery ? r.battery : r.success;
        for (std::size_t i = 0; i < r.steps.size(); ++i)
          per_seed += fmt(r.steps[i]) + " " + dat(values[i]) + " " + std::to_string(r.seed) + "\n";
        per_seed += "\n";
      }
      f.data.push_back({file, mean});
      f.data.push_back({seed_file, per_seed});
      const std::string col = gp_quote(colour(c.method));
      bands += (bands.empty() ? "" : ", ") + gp_quote(file) +
               " using ($1/1000):5:6 with filledcurves fill transparent solid 0.15 noborder lc rgb " + col + " notitle";
      seeds += ", " + gp_quote(seed_file) + " using ($1/1000):2 with lines lw 0.8 lc rgb " + col + " notitle";
      lines += ", " + gp_quote(file) + " using ($1/1000):2 with lines lw 3 lc rgb " + col + " title " +
               gp_quote(c.method.label + " (" + std::to_string(c.runs.size()) + " seeds)");
    }
    if (f.data.empty()) continue;
    f.script = "set title " + gp_quote(battery ? "Battery used at the learning-curve evaluations" : title) +
               "\nset xlabel \"training steps (thousands)\"\nset ylabel " +
               gp_quote(battery ? "battery used (%)" : "success rate (%)") +
               "\nset grid\nset key outside right top\nset yrange [-2:102]\nplot " + bands + seeds + lines + "\n";
    f.width = 1000;
    figs.push_back(f);
  }
  return figs;
}

// Battery used against success (left) and against the crash rate (right),
// one point per main run, the method means with ±1 sd in both directions,
// and the paper's claimed means (it gives no crash rate).
std::optional<Figure> tradeoff_figure(const FigureData& d) {
  if (d.tradeoff.empty()) return std::nullopt;
  Figure f;
  f.name = "tradeoff";
  f.caption = "Energy/success trade-off and crashes (main runs): battery used against success (left) and against "
              "the share of episodes ended by a collision (right), one small point per run, the method's mean ± 1 sd "
              "as a large point with error bars, the paper's claimed means as open squares (it reports no crashes)";
  std::string success_plots, crash_plots;
  for (const auto& m : d.tradeoff) {
    std::string runs = "# battery success crash seed\n";
    for (const auto& r : m.runs)
      runs += dat(r.battery) + " " + dat(r.success) + " " + dat(r.crash) + " " + std::to_string(r.seed) + "\n";
    const std::string mean = "# battery_mean battery_sd success_mean success_sd runs crash_mean crash_sd\n" +
                             dat(m.battery.mean) + " " + dat(sd_or_zero(m.battery)) + " " + dat(m.success.mean) + " " +
                             dat(sd_or_zero(m.success)) + " " + std::to_string(m.runs.size()) + " " +
                             dat(m.crash.mean) + " " + dat(sd_or_zero(m.crash)) + "\n";
    const std::string key = m.method.key;
    const std::string runs_file = gp_quote("tradeoff_" + key + "_runs.dat");
    const std::string mean_file = gp_quote("tradeoff_" + key + "_mean.dat");
    f.data.push_back({"tradeoff_" + key + "_runs.dat", runs});
    f.data.push_back({"tradeoff_" + key + "_mean.dat", mean});
    const std::string col = gp_quote(colour(m.method));
    const std::string title = gp_quote(m.method.label + " (" + std::to_string(m.runs.size()) + " runs)");
    success_plots += std::string(success_plots.empty() ? "" : ", ") + runs_file +
                     " using 1:2 with points pt 7 ps 0.9 lc rgb " + col + " notitle, " + mean_file +
                     " using 1:3:2:4 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb " + col + " notitle";
    crash_plots += std::string(crash_plots.empty() ? "" : ", ") + runs_file +
                   " using 1:3 with points pt 7 ps 0.9 lc rgb " + col + " notitle, " + mean_file +
                   " using 1:6:2:7 with xyerrorbars pt 7 ps 2.2 lw 2 lc rgb " + col + " title " + title;
  }
  std::string claims = "# label battery_mean battery_sd success_mean success_sd (the paper's Table 7)\n";
  for (const auto& p : d.tradeoff_paper)
    claims += gp_quote(p.label) + " " + dat(p.battery.mean) + " " + dat(p.battery.sd) + " " + dat(p.success.mean) +
              " " + dat(p.success.sd) + "\n";
  f.data.push_back({"tradeoff_paper.dat", claims});
  success_plots += ", \"tradeoff_paper.dat\" using 2:4 with points pt 4 ps 2 lw 2 lc rgb \"#000000\" notitle, "
                   "\"tradeoff_paper.dat\" using 2:4:1 with labels offset 0,1.3 font \",9\" notitle";
  // The legend goes with the right panel; the open squares are named in the left panel's title.
  f.script = "set multiplot layout 1,2 title \"Energy/success trade-off and crashes (main runs)\"\n"
             "set xlabel \"battery used (%, mean over the evaluation episodes of a run)\"\nset grid\nset xrange [0:*]\n"
             "set title \"success (open squares: the paper's claimed means)\"\nset ylabel \"success rate (%)\"\n"
             "set key off\nset yrange [-5:108]\nplot " + success_plots + "\n"
             "set xrange [0:GPVAL_X_MAX]\nset title \"crashes\"\nset ylabel \"crash rate (% of episodes ended by a collision)\"\n"
             "set key outside right top\nset yrange [-1:*]\nplot " + crash_plots + "\nunset multiplot\n";
  f.width = 1600;
  f.height = 620;
  return f;
}

// Two bars with error bars per row of `dat` (columns: label, mean, error,
// mean, error), on a 0-105 % axis; `many` rows get slanted labels and a
// wider image.
Figure paired_bars_figure(const std::string& name, const std::string& caption, const std::string& dat,
                          const std::string& title, const std::string& xlabel, const std::string& ylabel,
                          const std::string& first, const std::string& second, bool many) {
  Figure f;
  f.name = name;
  f.caption = caption;
  f.data.push_back({name + ".dat", dat});
  f.script = "set title \"" + title + "\"\nset xlabel \"" + xlabel + "\"\nset ylabel \"" + ylabel +
             "\"\nset yrange [0:105]\nset grid ytics\n"
             "set style data histograms\nset style histogram errorbars gap 2 lw 1.5\n"
             "set style fill solid 0.7 border -1\nset key top right\n" +
             std::string(many ? "set xtics rotate by -25\n" : "") + "plot \"" + name +
             ".dat\" using 2:3:xtic(1) title \"" + first + "\" lc rgb \"#1f77b4\", \"\" using 4:5 title \"" + second +
             "\" lc rgb \"#ff7f0e\"\n";
  f.width = many ? 1100 : 900;
  return f;
}

std::optional<Figure> ablation_figure(const AblationTable& t) {
  std::string d = "# mode success_mean success_sd battery_mean battery_sd runs\n";
  int rows = 0;
  for (const auto& b : t.blocks)
    for (const auto& r : b.rows) {
      if (r.runs == 0) continue;
      d += gp_quote(row_label(t.blocks.size(), b.sac, r.mode)) + " " + dat(r.success.mean) + " " +
           dat(sd_or_zero(r.success)) + " " + dat(r.battery.mean) + " " + dat(sd_or_zero(r.battery)) + " " +
           std::to_string(r.runs) + "\n";
      ++rows;
    }
  if (rows == 0) return std::nullopt;
  return paired_bars_figure("ablation",
                            "Reward ablation (SAC): success and battery used per reward mode, mean ± 1 sd over seeds",
                            d, "Reward ablation (SAC)", "reward mode", "% (success rate; battery used)", "success (%)",
                            "battery used (%)", rows > 4);
}

std::optional<Figure> trajectory_figure(const FigureData& d) {
  // The panel title names the run and how the episode ended.
  if (!d.success && !d.failure) return std::nullopt;
  Figure f;
  f.name = "trajectories";
  f.caption = "Sample evaluation trajectories: top, seen from above (x, y); bottom, from the side (x, altitude z); "
              "the path coloured by altitude, obstacles as circles of their radius, start (open circle) and goal "
              "(star); the titles say how each episode ended";
  std::string s = "set multiplot layout 2,2 columnsfirst\nset size ratio -1\nset grid\nset key bottom right "
                  "font \",9\"\nset palette defined (-5 \"#3b0f70\", 0 \"#1b9e77\", 5 \"#d95f02\")\n"
                  "set cbrange [-5:5]\nset cblabel \"altitude z (m)\"\n";
  int panel = 0;
  for (const auto* sample : {d.success ? &*d.success : nullptr, d.failure ? &*d.failure : nullptr}) {
    const std::string tag = panel == 0 ? "success" : "failure";
    ++panel;
    if (!sample) {
      s += "set title \"no " + tag + " recorded\"\nset xrange [-5:5]\nset yrange [-5:5]\nplot NaN notitle\nplot NaN notitle\n";
      continue;
    }
    const RecordedEpisode& e = sample->episode;
    // Obstacles are spheres: circles of their radius seen from above (x, y) and from the side (x, z).
    std::string obstacles = "# x y radius\n", obstacles_side = "# x z radius\n";
    for (const auto& o : e.obstacles) {
      obstacles += fmt(o[0]) + " " + fmt(o[1]) + " " + fmt(e.obstacle_radius) + "\n";
      obstacles_side += fmt(o[0]) + " " + fmt(o[2]) + " " + fmt(e.obstacle_radius) + "\n";
    }
    std::string path = "# x y z\n";
    for (const auto& p : e.path) path += fmt(p[0]) + " " + fmt(p[1]) + " " + fmt(p[2]) + "\n";
    auto coord = [](const std::vector<double>& v, std::size_t i) { return v.size() > i ? fmt(v[i]) : "0"; };
    const std::string ends = "# x y z\n" + coord(e.start, 0) + " " + coord(e.start, 1) + " " + coord(e.start, 2) + "\n" +
                             coord(e.goal, 0) + " " + coord(e.goal, 1) + " " + coord(e.goal, 2) + "\n";
    const std::string ob = "trajectory_" + tag + "_obstacles.dat", pa = "trajectory_" + tag + "_path.dat",
                      en = "trajectory_" + tag + "_ends.dat", ob_side = "trajectory_" + tag + "_obstacles_side.dat";
    f.data.push_back({ob, obstacles});
    f.data.push_back({ob_side, obstacles_side});
    f.data.push_back({pa, path});
    f.data.push_back({en, ends});
    const std::string title = sample->method_label + ", " + e.ending + ": " + sample->run_id + ", episode " +
                              std::to_string(e.episode);
    for (const bool side : {false, true}) {
      const std::string v = side ? "1:3" : "1:2";  // x-y from above, x-z from the side
      s += "set title " + gp_quote(title + (side ? " (side view)" : " (from above)")) +
           "\nset xrange [-5:5]\nset yrange [-5:5]\nset xlabel \"x (m)\"\nset ylabel " +
           gp_quote(side ? "altitude z (m)" : "y (m)") + "\nplot " + gp_quote(side ? ob_side : ob) +
           " using 1:2:3 with circles fill transparent solid 0.3 lc rgb \"#7f7f7f\" title \"obstacle\", " + gp_quote(pa) +
           " using " + v + ":3 with lines lw 2.5 lc palette title \"path\", " + gp_quote(en) + " every ::0::0 using " +
           v + " with points pt 6 ps 2.5 lw 2 lc rgb \"#000000\" title \"start\", " + gp_quote(en) + " every ::1::1 using " +
           v + " with points pt 3 ps 2.5 lw 2 lc rgb \"#000000\" title \"goal\"\n";
    }
  }
  s += "unset multiplot\n";
  f.script = s;
  f.width = 1200;
  f.height = 1150;
  return f;
}

std::optional<Figure> robustness_figure(const RobustnessTable& t) {
  std::string d = "# condition retrained_mean retrained_sd not_retrained_mean not_retrained_sd\n";
  bool any = false;
  int rows = 0;
  std::string seeds_line;
  const std::size_t methods = t.blocks.size();
  // The error bar: the sd of two or more runs, 0 for one, none for none.
  auto error = [](const Stat& s) { return s.n >= 2 ? s.sd : (s.n ? 0.0 : kNaN); };
  for (const auto& b : t.blocks) {
    const std::string part = (methods > 1 ? row_label(methods, b.sac, "") : std::string()) + format::seeds_text(b.seeds);
    seeds_line += (seeds_line.empty() ? "" : "; ") + part;
    for (const auto& r : b.rows) {
      const Stat& sr = r.retrained_success;
      const Stat& sn = r.not_retrained_success;
      any = any || sr.n > 0 || sn.n > 0;
      d += gp_quote(row_label(methods, b.sac, r.condition.name)) + " " + dat(sr.mean) + " " + dat(error(sr)) + " " +
           dat(sn.mean) + " " + dat(error(sn)) + "\n";
      ++rows;
    }
  }
  if (!any) return std::nullopt;
  return paired_bars_figure(
      "robustness",
      "Robustness of SAC: success under each condition, retrained vs clean-trained (not retrained), mean ± 1 sd", d,
      "Robustness of SAC (seeds " + seeds_line + ")",
      "condition (noise5: sensor noise 0.05; noise10: 0.10; wind05: wind 0.5; noise5_wind03: both)",
      "success rate (%)", "retrained", "not retrained", rows > 5);
}

std::optional<Figure> efficiency_figure(const SampleEfficiencyTable& t) {
  // One bar per learner with a curve, at x = 0, 1, ...; a method that never
  // reached 50% gets no bar but a label saying so.
  std::string steps = "# x label steps_to_50_mean sd reached runs\n", auc = "# x label auc_mean sd runs\n";
  std::string never = "# x label (methods with no run reaching 50%)\n";
  int x = 0, n_never = 0;
  double top = 0, last_step = 0;
  std::string xtics;
  for (const auto& e : t.rows) {
    if (e.runs == 0) continue;
    last_step = std::max(last_step, e.last_step);
    const std::string& label = e.method.label;
    const std::string name = label + " (" + std::to_string(e.reached) + "/" + std::to_string(e.runs) + ")";
    xtics += std::string(xtics.empty() ? "" : ", ") + gp_quote(label) + " " + std::to_string(x);
    if (e.reached > 0) {
      const double sd = sd_or_zero(e.steps);
      steps += std::to_string(x) + " " + gp_quote(name) + " " + dat(e.steps.mean) + " " + dat(sd) + " " +
               std::to_string(e.reached) + " " + std::to_string(e.runs) + "\n";
      top = std::max(top, e.steps.mean + sd);
    } else {
      never += std::to_string(x) + " " + gp_quote("never reached 50% (0/" + std::to_string(e.runs) + " runs)") + "\n";
      ++n_never;
    }
    auc += std::to_string(x) + " " + gp_quote(label) + " " + dat(e.auc.mean) + " " + dat(sd_or_zero(e.auc)) + " " +
           std::to_string(e.runs) + "\n";
    ++x;
  }
  if (x == 0) return std::nullopt;
  const double ymax = std::max(top, last_step) * 1.05;
  Figure f;
  f.name = "sample_efficiency";
  f.caption = "Sample efficiency: (a) steps to 50% success, mean ± sd over the runs that reached it (reached/runs "
              "in the label; methods that never reached it marked as such); (b) normalised AUC of the success "
              "curve, mean ± sd";
  f.data.push_back({"efficiency_steps.dat", steps});
  f.data.push_back({"efficiency_never.dat", never});
  f.data.push_back({"efficiency_auc.dat", auc});
  std::string s = "set multiplot layout 1,2\nset style fill solid 0.7 border -1\nset boxwidth 0.6\nset grid ytics\n"
                  "unset key\nset xrange [-0.6:" + dat(x - 0.4) + "]\nset xtics (" + xtics + ")" +
                  (x > 4 ? " rotate by -30" : "") + "\nset bmargin " + (x > 4 ? "6" : "4") + "\n";
  s += "set title \"(a) training steps to 50% success\"\nset xlabel \"method\"\nset ylabel \"training steps\"\n"
       "set yrange [0:" + dat(ymax > 0 ? ymax : 1.0) + "]\n";
  std::string plot_a;
  if (x - n_never > 0)
    plot_a = "\"efficiency_steps.dat\" using 1:3 with boxes lc rgb \"#1f77b4\", \"efficiency_steps.dat\" using "
             "1:3:4 with yerrorbars ps 0 lw 1.5 lc rgb \"#000000\", \"efficiency_steps.dat\" using 1:(0):(sprintf(\"%d/%d "
             "runs\", $5, $6)) with labels offset 0,0.8 font \",9\" tc rgb \"#ffffff\"";
  if (n_never > 0)
    plot_a += std::string(plot_a.empty() ? "" : ", ") + "\"efficiency_never.dat\" using 1:(" + dat(ymax * 0.04) +
              "):2 with labels rotate by 90 left font \",10\" tc rgb \"#d62728\"";
  s += "plot " + plot_a + "\n";
  s += "set title \"(b) normalised AUC of the success curve\"\nset ylabel \"AUC (0-1)\"\nset yrange [0:1.05]\n"
       "plot \"efficiency_auc.dat\" using 1:3 with boxes lc rgb \"#2ca02c\", \"efficiency_auc.dat\" using 1:3:4 "
       "with yerrorbars ps 0 lw 1.5 lc rgb \"#000000\"\nunset multiplot\n";
  f.script = s;
  f.width = 1200;
  return f;
}

std::optional<Figure> density_figure(const DensityTable& t) {
  Figure f;
  f.name = "density";
  f.caption = "Obstacle density: success (%) against the number of obstacles, mean ± 1 sd over seeds";
  std::string plots;
  for (const auto& c : t.columns) {
    std::string d = "# obstacles mean sd runs\n";
    int rows = 0;
    for (int k : t.levels) {
      const Stat& s = c.success.at(k);
      if (s.n == 0) continue;
      d += std::to_string(k) + " " + dat(s.mean) + " " + dat(sd_or_zero(s)) + " " + std::to_string(s.n) + "\n";
      ++rows;
    }
    if (rows == 0) continue;  // (a column the table keeps for the paper, without a run)
    const std::string file = "density_" + c.method.key + ".dat";
    f.data.push_back({file, d});
    plots += (plots.empty() ? "" : ", ") + gp_quote(file) + " using 1:2:3 with yerrorlines lw 2 pt 7 lc rgb " +
             gp_quote(colour(c.method)) + " title " + gp_quote(c.method.label);
  }
  if (f.data.empty()) return std::nullopt;
  f.script = "set title \"Obstacle density\"\nset xlabel \"obstacles in the arena\"\nset ylabel \"success rate (%)\"\n"
             "set xrange [2:18]\nset xtics (4, 8, 12, 16)\nset yrange [-3:103]\nset grid\nset key outside right top\nplot " +
             plots + "\n";
  return f;
}

// Runs gnuplot on dir/<script> in dir; what it prints (at most 1 MiB of it)
// is appended to `log`.
bool run_gnuplot(const fs::path& dir, const std::string& script, std::string& log) {
  int pipe_fds[2];
  if (::pipe2(pipe_fds, O_CLOEXEC) != 0) return false;
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(pipe_fds[0]);
    ::close(pipe_fds[1]);
    return false;
  }
  if (pid == 0) {
    if (::chdir(dir.c_str()) != 0) ::_exit(126);
    ::dup2(pipe_fds[1], 1);
    ::dup2(pipe_fds[1], 2);
    ::execlp("gnuplot", "gnuplot", script.c_str(), static_cast<char*>(nullptr));
    ::_exit(127);
  }
  ::close(pipe_fds[1]);
  char chunk[4096];
  for (;;) {
    const ssize_t n = ::read(pipe_fds[0], chunk, sizeof chunk);
    if (n < 0 && errno == EINTR) continue;
    if (n <= 0) break;
    if (log.size() < (1u << 20)) log.append(chunk, static_cast<std::size_t>(n));
  }
  ::close(pipe_fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0)
    if (errno != EINTR) return false;
  return WIFEXITED(status) && WEXITSTATUS(status) == 0;
}

bool gnuplot_available() {
  const char* path = std::getenv("PATH");
  if (!path) return false;
  std::stringstream ss(path);
  std::string dir;
  while (std::getline(ss, dir, ':'))
    if (!dir.empty() && ::access((fs::path(dir) / "gnuplot").c_str(), X_OK) == 0) return true;
  return false;
}

// Why they crash: each analysed crash at the elevation of what it hit (seen
// from the drone at contact) and its speed, one point style per category:
// the rays are horizontal, so what lies well above or below was never read.
std::optional<Figure> crash_figure(const CrashTable& t) {
  if (t.rows.empty()) return std::nullopt;
  Figure f;
  f.name = "crashes";
  f.caption = "Why they crash: each analysed crash of the main runs at the elevation of what it hit, seen from the "
              "drone at contact (+90: straight above), and its speed, by category (docs/safety.md)";
  struct Style {
    CrashCategory category;
    const char *title, *colour;
    int point;
  };
  const Style styles[] = {{CrashCategory::seen_in_time, "read in time to brake", "#2ca02c", 7},
                          {CrashCategory::seen_too_late, "read too late to brake", "#9467bd", 3},
                          {CrashCategory::out_of_plane, "out of the rays' plane", "#d62728", 9},
                          {CrashCategory::between_rays, "between the rays", "#ff7f0e", 5},
                          {CrashCategory::floor_ceiling, "floor or ceiling", "#1f77b4", 11},
                          {CrashCategory::side_wall, "side wall, unread", "#7f7f7f", 13}};
  std::string plots;
  for (const auto& st : styles) {
    std::string rows = "# contact_elevation_deg contact_speed velocity_elevation_deg run episode\n";
    int n = 0;
    for (const auto& r : t.rows) {
      if (r.crash.category != st.category) continue;
      rows += dat(r.crash.contact_elevation_deg) + " " + dat(r.crash.contact_speed) + " " +
              dat(r.crash.velocity_elevation_deg) + " " + r.run_id + " " + std::to_string(r.episode) + "\n";
      ++n;
    }
    if (n == 0) continue;
    const std::string file = "crashes_" + std::string(to_string(st.category)) + ".dat";
    f.data.push_back({file, rows});
    plots += std::string(plots.empty() ? "" : ", ") + gp_quote(file) + " using 1:2 with points pt " +
             std::to_string(st.point) + " ps 1.6 lc rgb " + gp_quote(st.colour) + " title " +
             gp_quote(std::string(st.title) + " (" + std::to_string(n) + ")");
  }
  f.script = "set title \"Crashes: where the obstacle or wall hit lay, and how fast\"\n"
             "set xlabel \"elevation of what was hit, seen from the drone at contact (degrees; the rays lie at 0)\"\n"
             "set ylabel \"speed at contact (m/s)\"\nset grid\nset xrange [-95:95]\nset yrange [0:3.2]\n"
             "set xtics -90,30,90\nset key outside right top\nplot " + plots + "\n";
  f.width = 1100;
  return f;
}

}  // namespace

std::vector<Figure> figures(const Analysis& a) {
  std::vector<Figure> figs;
  if (auto t = tradeoff_figure(a.figures)) figs.push_back(*t);
  for (auto& l : learning_figures(a.figures.learning)) figs.push_back(l);
  for (auto maybe : {ablation_figure(a.ablation), trajectory_figure(a.figures), robustness_figure(a.robustness),
                     efficiency_figure(a.efficiency), density_figure(a.density), crash_figure(a.crashes)})
    if (maybe) figs.push_back(*maybe);
  if (a.transfer)
    for (auto& f : transfer_figures(*a.transfer)) figs.push_back(f);
  if (a.future_work)  // the sample_efficiency group's curves: sample_efficiency_curves_success / _battery
    for (auto& f : learning_figures(a.future_work->curves, "sample_efficiency_curves",
                                    "Sample efficiency group: learning curves"))
      figs.push_back(f);
  return figs;
}

DrawnFigures write_figures(const fs::path& dir, const std::vector<Figure>& figs, bool draw) {
  // `dir` is new (the report's staged directory): nothing of an earlier
  // report is removed here, so a report killed while drawing leaves the
  // earlier one whole.
  fs::create_directories(dir);
  DrawnFigures out;
  bool gnuplot_missing = false;
  std::string log;
  for (const auto& f : figs) {
    for (const auto& [file, text] : f.data) io::StagedDirectory::write_new_file(dir / file, text);
    io::StagedDirectory::write_new_file(dir / (f.name + ".gp"), terminal(f.name, f.width, f.height) + f.script);
    const fs::path png = dir / (f.name + ".png");
    bool drawn = false;
    if (draw && !gnuplot_missing) {
      const bool ok = run_gnuplot(dir, f.name + ".gp", log);
      drawn = ok && fs::exists(png) && fs::file_size(png) > 0;
      if (!ok && !fs::exists(png) && !gnuplot_available()) gnuplot_missing = true;
    }
    if (drawn)
      out.drawn.push_back(png);
    else
      out.not_drawn.push_back(f.name);
  }
  // gnuplot said nothing: no empty log left beside the figures.
  if (!log.empty()) io::StagedDirectory::write_new_file(dir / "gnuplot.log", log);
  return out;
}

}  // namespace ag::apps::report
