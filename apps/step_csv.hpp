#pragma once
// The per-step CSV of `aerograd replay` and `aerograd baseline --scenario`:
// one row per step (row 0: the state after the reset) with the state, the
// reward and its terms, the observation and how the step ended
// (docs/environment.md lists the columns). Written to FILE.tmp and renamed
// into place only when complete.
#include <aerograd/env/drone_env.hpp>

#include <filesystem>
#include <fstream>

namespace ag::apps {

class StepCsv {
 public:
  // Opens `out`.tmp and writes the header; std::runtime_error if it cannot.
  explicit StepCsv(std::filesystem::path out);
  StepCsv(const StepCsv&) = delete;
  StepCsv& operator=(const StepCsv&) = delete;
  ~StepCsv();  // an uncommitted file is removed

  // The environment's state after the step (or the reset) that gave these.
  void row(const env::DroneEnv& e, double reward, const env::StepInfo& info, const env::Observation& obs,
           bool terminated, bool truncated);
  // Flushes, checks and renames the file into place; std::runtime_error on failure.
  void commit();

 private:
  std::filesystem::path out_, tmp_;
  std::ofstream file_;
  bool committed_ = false;
};

}  // namespace ag::apps
