#include "archive.hpp"

#include "experiments.hpp"
#include "outputs.hpp"
#include "run_files.hpp"
#include "run_id.hpp"

#include <algorithm>
#include <set>
#include <stdexcept>
#include <cerrno>

#include <signal.h>
#include <unistd.h>

namespace ag::apps {
namespace fs = std::filesystem;

std::vector<std::string> archived_files() {
  std::vector<std::string> files = {"config.json", "episodes.csv", "curve.csv", "eval.json"};
  for (const auto& c : robustness_conditions()) files.push_back("eval_" + c.name + ".json");
  files.push_back(std::string("eval_") + kTransferPointMassEval + ".json");
  files.push_back(std::string("eval_") + kTransferVelocityOnlyEval + ".json");
  files.push_back("trajectories.csv");
  files.push_back(std::string("trajectories_") + kTransferPointMassEval + ".csv");
  files.push_back(kCompleteMarker);
  return files;
}

namespace {

// An archive killed by an earlier build left ".DEST.archive-PID" beside dest.
void remove_legacy_leftovers(const fs::path& dest) {
  const std::string prefix = "." + dest.filename().string() + ".archive-";
  std::error_code ec;
  for (fs::directory_iterator it(dest.parent_path(), ec), end; !ec && it != end; it.increment(ec)) {
    const std::string name = it->path().filename().string();
    if (name.rfind(prefix, 0) != 0) continue;
    const std::string pid = name.substr(prefix.size());
    if (pid.empty() || pid.find_first_not_of("0123456789") != std::string::npos || pid.size() > 9) continue;
    if (::kill(static_cast<pid_t>(std::stol(pid)), 0) == 0 || errno != ESRCH) continue;
    std::error_code ignored;
    fs::remove_all(it->path(), ignored);
  }
}

bool inside(const fs::path& path, const fs::path& dir) {
  const fs::path rel = path.lexically_relative(dir);
  return !rel.empty() && *rel.begin() != "..";
}

}  // namespace

ArchiveResult archive_study(const fs::path& root_in, const fs::path& dest_in, bool main_trajectories_only,
                            const std::vector<std::string>& groups) {
  for (const auto& g : groups) {
    bool known = false;
    for (RunGroup group : {RunGroup::main, RunGroup::ablation, RunGroup::robustness, RunGroup::density, RunGroup::transfer,
                            RunGroup::safety, RunGroup::sample_efficiency})
      known = known || g == to_string(group);
    if (!known)
      throw std::invalid_argument("archive: --groups '" + g +
                                  "' is not a group of the study (allowed: main, ablation, robustness, density, transfer, "
                                  "safety, sample_efficiency)");
  }
  if (!fs::is_directory(root_in))
    throw std::invalid_argument("archive: study root '" + root_in.string() + "' is not a directory");
  const fs::path root = fs::weakly_canonical(fs::absolute(root_in));
  const fs::path dest = fs::weakly_canonical(fs::absolute(dest_in));
  if (fs::exists(dest) && (!fs::is_directory(dest) || !fs::is_empty(dest)))
    throw std::invalid_argument("archive: destination '" + dest_in.string() +
                                "' exists and is not an empty directory; give a new or empty directory");
  if (dest == root || inside(dest, root))
    throw std::invalid_argument("archive: destination '" + dest_in.string() + "' lies inside the study root '" +
                                root_in.string() + "'; give a directory outside it");

  ArchiveResult result;
  struct Found {
    std::string id;
    fs::path dir;
    RunGroup group;
    bool operator<(const Found& o) const { return id < o.id; }
  };
  std::vector<Found> runs;
  for (auto it = fs::recursive_directory_iterator(root); it != fs::recursive_directory_iterator(); ++it) {
    if (!it->is_directory()) continue;
    const fs::path dir = it->path();
    const std::string id = dir.lexically_relative(root).generic_string();
    if (run_is_complete(dir)) {
      it.disable_recursion_pending();
      std::string reason;
      if (const auto rid = RunId::parse(id, &reason)) {
        if (groups.empty() || std::find(groups.begin(), groups.end(), std::string(to_string(rid->group))) != groups.end())
          runs.push_back({id, dir, rid->group});
      } else
        result.skipped.push_back(id + ": " + reason);
    } else if (fs::exists(dir / "config.json")) {
      result.incomplete.push_back(id);
    }
  }
  if (runs.empty())
    throw std::runtime_error("archive: no complete run of the study (" + std::string(run_id_forms()) + ") under '" +
                             root_in.string() + "'");
  std::sort(runs.begin(), runs.end());
  std::sort(result.skipped.begin(), result.skipped.end());
  std::sort(result.incomplete.begin(), result.incomplete.end());
  for (const auto& [id, dir, group] : runs)
    for (const char* required : {"config.json", "eval.json"})
      if (!fs::is_regular_file(dir / required))
        throw std::runtime_error("archive: run '" + id + "' is complete but has no " + required);

  // The archive is assembled in a new directory beside dest and put in
  // place at once (outputs.hpp): a kill or a full disk leaves nothing at
  // dest, and the next archive to dest removes what the killed one left.
  OutputClaim claim;
  claim.kind = "study";
  claim.command = "aerograd archive";
  claim.option = "archive: destination";
  claim.replaces = false;
  claim.inputs = {{"runs", runs.size()}, {"from", root.filename().string()}};
  if (!groups.empty()) claim.inputs["groups"] = groups;
  for (const auto& found : runs) claim.entries.insert(fs::path(found.id).begin()->string());
  claim.directories = claim.entries;
  OwnedOutput output(dest, claim, /*force=*/false);
  remove_legacy_leftovers(dest);
  const fs::path staged = output.staged();
  for (const auto& [id, dir, group] : runs) {
    fs::create_directories(staged / id);
    for (const auto& name : archived_files()) {
      const fs::path from = dir / name;
      if (!fs::is_regular_file(from)) continue;
      if (main_trajectories_only && group != RunGroup::main && name.rfind("trajectories", 0) == 0) continue;
      // Bounded as the report reads them: a JSON file, a CSV log, COMPLETE.
      const bool is_json = name.size() > 5 && name.compare(name.size() - 5, 5, ".json") == 0;
      io::StagedDirectory::copy_new_file(from, staged / id / name,
                                         is_json                 ? env::kMaxJsonFileBytes
                                         : name == kCompleteMarker ? kMaxCompleteMarkerBytes
                                                                   : kMaxCsvFileBytes);
      result.bytes += fs::file_size(from);
    }
    result.runs.push_back(id);
  }
  output.commit();
  return result;
}

}  // namespace ag::apps
