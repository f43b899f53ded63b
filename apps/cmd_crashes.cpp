// aerograd crashes ROOT: why a study's learned agents crash (docs/safety.md),
// one CSV row per analysed crash on stdout, the same analysis as the
// report's section "Why they crash" (report/analysis.hpp, crash_table).
#include "commands.hpp"
#include "report/analysis.hpp"
#include "run_files.hpp"

#include <cmath>
#include <cstdio>
#include <memory>

namespace ag::apps {

namespace {

std::string cell(double v) { return std::isfinite(v) ? fmt(v) : ""; }

}  // namespace

void register_crashes(CLI::App& app) {
  auto root = std::make_shared<std::string>();
  CLI::App* cmd = app.add_subcommand(
      "crashes",
      "Why the learned agents of a study crash: every evaluation episode of a main run that ended by a crash or "
      "out of bounds and whose path trajectories.csv holds, replayed in its arena (docs/safety.md); one CSV row "
      "per crash on stdout, a summary per algorithm on stderr");
  cmd->add_option("root", *root, "A study root (as `aerograd experiment` or `aerograd archive` wrote it)")
      ->check(non_empty_path())
      ->required();
  cmd->callback([root] {
    const report::CrashTable t = report::crash_table(report::load_study(*root));
    std::string out =
        "method,run,episode,hit,obstacle,contact_speed,velocity_elevation_deg,contact_elevation_deg,closest_ray_m,"
        "warning_m,warning_margin_m,reads,window,in_plane,ever_read,category,tilted_warning_margin_m,tilted_in_time\n";
    for (const auto& r : t.rows) {
      const CrashAnalysis& c = r.crash;
      out += r.method_key + "," + r.run_id + "," + std::to_string(r.episode) + "," + std::string(to_string(c.kind)) +
             "," + std::to_string(c.obstacle) + "," + cell(c.contact_speed) + "," + cell(c.velocity_elevation_deg) +
             "," + cell(c.contact_elevation_deg) + "," + cell(c.closest_ray_m) + "," + cell(c.warning_m) + "," +
             cell(c.warning_margin_m) + "," + std::to_string(c.reads) + "," + std::to_string(c.window_size) + "," +
             std::to_string(c.in_plane) + "," + (c.ever_read ? "1" : "0") + "," + std::string(to_string(c.category)) +
             "," + cell(c.tilted_warning_margin_m) + "," + (c.tilted_in_time() ? "1" : "0") + "\n";
    }
    std::fputs(out.c_str(), stdout);
    for (const auto& m : t.methods) {
      std::string line = m.method.key + ": " + std::to_string(m.crashes) + " crashes in " +
                         std::to_string(m.episodes) + " episodes, " + std::to_string(m.recorded) + " analysed";
      for (const auto& [c, n] : m.categories) line += std::string(", ").append(to_string(c)) + " " + std::to_string(n);
      int tilted = 0;
      for (const auto& r : t.rows) tilted += r.method_key == m.method.key && r.crash.tilted_in_time();
      line += "; read in time with the tilted rays too: " + std::to_string(tilted);
      std::fprintf(stderr, "%s\n", line.c_str());
    }
  });
}

}  // namespace ag::apps
