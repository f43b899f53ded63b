// docs/tuning.md's table "The tilted rays: chosen on seeds 42 and 123" is
// the committed runs' own summaries (results/tuning/tilted-rays), row for
// row, and those runs are what the table says they are: the tuned SAC
// preset with the tilted rays, trained with or without the shield, evaluated
// on 400 episodes with or without it.
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace fs = std::filesystem;
using nlohmann::json;

namespace {

std::string slurp(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

std::vector<std::string> cells(const std::string& row) {
  std::vector<std::string> out;
  std::istringstream in(row);
  std::string cell;
  std::getline(in, cell, '|');  // before the first bar
  while (std::getline(in, cell, '|')) {
    const auto a = cell.find_first_not_of(' '), b = cell.find_last_not_of(' ');
    if (a != std::string::npos) out.push_back(cell.substr(a, b - a + 1));
  }
  return out;
}

std::string pct(double fraction_or_percent) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", fraction_or_percent);
  return buf;
}

TEST(CommittedResults, TheTiltedRaySelectionTableIsTheCommittedRuns) {
  const fs::path source(AEROGRAD_SOURCE_DIR);
  const std::string doc = slurp(source / "docs" / "tuning.md");
  const auto start = doc.find("## The tilted rays: chosen on seeds 42 and 123");
  ASSERT_NE(start, std::string::npos);
  std::istringstream in(doc.substr(start));
  int rows = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.rfind("| 42 |", 0) != 0 && line.rfind("| 123 |", 0) != 0) {
      if (rows > 0 && line.empty()) break;
      continue;
    }
    const auto c = cells(line);
    ASSERT_EQ(c.size(), 6u) << line;
    const bool trained_shield = c[1] == "with the shield", eval_shield = c[2] == "with";
    const std::string run = "sac_tilted_" + std::string(trained_shield ? "shield" : "plain") + "_s" + c[0] + "_e400" +
                            (eval_shield ? "_sh" : "");
    const fs::path dir = source / "results" / "tuning" / "tilted-rays" / run;
    const json config = json::parse(slurp(dir / "config.json"));
    const json summary = json::parse(slurp(dir / "eval.json")).at("summary");
    EXPECT_EQ(config.at("eval_episodes"), 400) << run;
    EXPECT_EQ(config.value("shield", false), eval_shield) << run;
    EXPECT_EQ(config.at("eval_env").at("tilted_rays"), true) << run;
    const fs::path trained = source / "results" / "tuning" / "tilted-rays" /
                             fs::path(config.at("weights_from").get<std::string>()).filename();
    const json trained_config = json::parse(slurp(trained / "config.json"));
    EXPECT_EQ(trained_config.at("preset"), "tuned") << run;
    EXPECT_EQ(trained_config.at("seed").get<int>(), std::stoi(c[0])) << run;
    EXPECT_EQ(trained_config.value("shield", false), trained_shield) << run;
    EXPECT_EQ(trained_config.at("train_env").at("tilted_rays"), true) << run;
    EXPECT_EQ(trained_config.at("steps"), 200000) << run;
    EXPECT_EQ(c[3], pct(100 * summary.at("success_rate").get<double>())) << run;
    EXPECT_EQ(c[4], pct(100 * (summary.at("crash_rate").get<double>() + summary.at("out_of_bounds_rate").get<double>())))
        << run;
    EXPECT_EQ(c[5], pct(summary.at("battery_used").get<double>())) << run;
    ++rows;
  }
  EXPECT_EQ(rows, 8);
}

}  // namespace
