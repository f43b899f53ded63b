#include "step_csv.hpp"

#include <stdexcept>
#include <system_error>

namespace ag::apps {

StepCsv::StepCsv(std::filesystem::path out) : out_(std::move(out)), tmp_(out_) {
  tmp_ += ".tmp";
  file_.open(tmp_);
  if (!file_) throw std::runtime_error(tmp_.string() + ": cannot open for writing");
  file_.precision(17);  // every double reads back exactly
  file_ << "step,x,y,z,vx,vy,vz,battery,reward,r_step,r_progress,r_energy,r_terminal";
  for (int i = 0; i < env::kObsDim; ++i) file_ << ",obs" << i;
  file_ << ",terminated,truncated,success,crash,out_of_bounds,depleted\n";
}

StepCsv::~StepCsv() {
  if (committed_) return;
  file_.close();
  std::error_code ec;
  std::filesystem::remove(tmp_, ec);
}

void StepCsv::row(const env::DroneEnv& e, double reward, const env::StepInfo& info, const env::Observation& obs,
                  bool terminated, bool truncated) {
  file_ << info.step << ',' << e.position().x() << ',' << e.position().y() << ',' << e.position().z() << ','
        << e.velocity().x() << ',' << e.velocity().y() << ',' << e.velocity().z() << ',' << e.battery() << ','
        << reward << ',' << info.terms.step << ',' << info.terms.progress << ',' << info.terms.energy << ','
        << info.terms.terminal;
  for (int i = 0; i < env::kObsDim; ++i) file_ << ',' << obs(i);
  file_ << ',' << int(terminated) << ',' << int(truncated) << ',' << int(info.success) << ',' << int(info.crash)
        << ',' << int(info.out_of_bounds) << ',' << int(info.depleted) << '\n';
}

void StepCsv::commit() {
  file_.flush();
  if (!file_) throw std::runtime_error(tmp_.string() + ": write failed");
  file_.close();
  std::error_code ec;
  std::filesystem::rename(tmp_, out_, ec);
  if (ec) throw std::runtime_error(out_.string() + ": cannot move the finished file into place: " + ec.message());
  committed_ = true;
}

}  // namespace ag::apps
