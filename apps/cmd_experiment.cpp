// aerograd experiment / aerograd run: the paper's study as independent runs,
// executed here (in-process or as GNU parallel processes) or emitted for
// GNU parallel and Slurm job arrays. No scheduler of our own.
#include "algorithms.hpp"
#include "commands.hpp"
#include "experiments.hpp"
#include "outputs.hpp"
#include "run.hpp"
#include "run_files.hpp"

#include <aerograd/nn/checkpoint.hpp>

#include <algorithm>
#include <charconv>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <set>
#include <sys/wait.h>
#include <unistd.h>

namespace ag::apps {
namespace fs = std::filesystem;
namespace {

// The items of a comma-separated list, empty ones included ("1," is "1" and
// ""): an empty item is refused by the callers, naming the option.
std::vector<std::string> split_list(const std::string& text) {
  std::vector<std::string> items;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = text.find(',', start);
    items.push_back(text.substr(start, comma == std::string::npos ? std::string::npos : comma - start));
    if (comma == std::string::npos) return items;
    start = comma + 1;
  }
}

void refuse_empty_items(const std::string& option, const std::string& text, const std::string& allowed) {
  if (text.empty())
    throw std::invalid_argument(option + " '': an empty list (" + allowed +
                                "); leave the option out for the default");
  for (const auto& item : split_list(text))
    if (item.empty())
      throw std::invalid_argument(option + " '" + text + "': an empty item in the list (" + allowed + ")");
}

std::vector<std::uint64_t> parse_seed_list(const std::string& text, const std::string& option = "--seeds") {
  refuse_empty_items(option, text, "expected e.g. 42,123,456");
  std::vector<std::uint64_t> seeds;
  for (const auto& item : split_list(text)) {
    // Decimal digits only, within 64 bits (as --seed of train): no sign, no wrap.
    std::uint64_t seed = 0;
    const char* end = item.data() + item.size();
    const auto [ptr, ec] = std::from_chars(item.data(), end, seed);
    if (item.find_first_not_of("0123456789") != std::string::npos || ec != std::errc() || ptr != end)
      throw std::invalid_argument(option + " '" + text + "': '" + item +
                                  "' is not a whole number in [0, 18446744073709551615] (expected e.g. 42,123,456)");
    seeds.push_back(seed);
  }
  return seeds;
}

std::string shell_quote(const std::string& s) {
  std::string q = "'";
  for (char c : s) q += c == '\'' ? std::string("'\\''") : std::string(1, c);
  return q + "'";
}

std::string self_exe() {
  std::error_code ec;
  const fs::path p = fs::read_symlink("/proc/self/exe", ec);
  return ec ? std::string("aerograd") : p.string();
}

struct ExperimentOptions {
  std::string name, out = "runs/study", seeds, retrain_seeds, algos, presets = "paper", emit;
  StudyOptions study;
  int jobs = 1;
  long checkpoint_every = 10'000;
  bool force = false;
  bool seeds_given = false, algos_given = false, retrain_seeds_given = false;
};

void run_experiment(ExperimentOptions& o) {
  // Given, a list is what it says: "" is refused, not read as the default.
  if (o.seeds_given) o.study.seeds = parse_seed_list(o.seeds);
  if (o.retrain_seeds_given) {
    if (o.name != "transfer")
      throw std::invalid_argument("--retrain-seeds " + o.retrain_seeds + ": only the transfer experiment retrains (this is " +
                                  o.name + ")");
    o.study.retrain_seeds = parse_seed_list(o.retrain_seeds, "--retrain-seeds");
  }
  if (o.study.train_on_quadrotor && o.name != "transfer")
    throw std::invalid_argument("--train-on-quadrotor: only the transfer experiment trains on the quadrotor (this is " +
                                o.name + ")");
  if (o.algos_given) {
    refuse_empty_items("--algos", o.algos, "allowed: sac, td3, crossq, redq, droq, ppo, dqn");
    o.study.algos = split_list(o.algos);
  }
  if (o.presets.empty() || o.presets.front() == ',' || o.presets.back() == ',' ||
      o.presets.find(",,") != std::string::npos)
    throw std::invalid_argument("--preset '" + o.presets + "': an empty preset in the list (allowed: paper, tuned)");
  o.study.presets = split_list(o.presets);
  const std::vector<PlannedRun> runs = plan_experiment(o.name, o.study);  // validates everything first
  std::vector<std::pair<double, std::string>> agents;  // each training run's agent: bytes, run id
  for (const auto& r : runs) {
    r.spec.validate();
    // Before jobs.txt is written: a run that could not allocate its agent fails here, not in its job.
    if (r.spec.trains()) {
      try {
        check_agent_memory(r.spec.algo, r.spec.algo_config);
      } catch (const std::invalid_argument& e) {
        throw std::invalid_argument("run " + r.id + ": " + e.what());
      }
      agents.emplace_back(agent_memory_bytes(r.spec.algo, r.spec.algo_config), r.id);
    }
  }
  // Run here with --jobs N, N agents live at once. (With --emit, where and
  // how many run at once is the caller's.)
  if (o.emit.empty() && o.jobs > 1) check_memory_at_once(std::move(agents), o.jobs);

  // The root goes into jobs.txt (one command a line) and experiment.sbatch:
  // a newline in it would split a job's line, or start a line of the script.
  auto control = [](char c) { return static_cast<unsigned char>(c) < 0x20 || c == 0x7f; };
  if (std::any_of(o.out.begin(), o.out.end(), control)) {
    std::string shown;  // the path with its control characters escaped, so that the message stays one line
    for (char c : o.out) {
      char escaped[8];
      std::snprintf(escaped, sizeof escaped, "\\x%02x", static_cast<unsigned>(static_cast<unsigned char>(c)));
      shown += control(c) ? std::string(escaped) : std::string(1, c);
    }
    throw std::invalid_argument("--out '" + shown +
                                "': holds a control character (a newline, a tab); the study root is written into "
                                "jobs.txt and experiment.sbatch, one command a line");
  }
  const fs::path root = fs::absolute(o.out);
  if (fs::exists(root) && !fs::is_directory(root))
    throw std::invalid_argument("--out " + o.out + ": exists and is not a directory");
  // A run is complete only for the configuration it was made with: every
  // run directory is checked against its plan before anything is written.
  std::set<std::string> forced;
  for (const auto& r : runs) {
    RunOptions probe;
    probe.resume = true;
    const RunDirectory found = inspect_run_directory(r.spec, root / r.id, probe);
    if (found.refusal.empty()) continue;
    if (!o.force || !found.forceable) throw std::invalid_argument("run " + r.id + ": " + found.refusal);
    probe.force = true;
    const RunDirectory again = inspect_run_directory(r.spec, root / r.id, probe);
    if (!again.refusal.empty()) throw std::invalid_argument("run " + r.id + ": " + again.refusal);
    forced.insert(r.id);
  }
  // The study root is the experiment's: new, empty, or holding its plan.
  // (Its runs are checked one by one above; plan/ by its own marker.)
  const fs::path plan_dir = root / "plan";
  // A plan written before markers: plan/ holds run specs (and jobs.txt,
  // experiment.sbatch) only.
  auto earlier_plan = [](const fs::path& dir) {
    std::error_code ec;
    bool any = false;
    for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
      const std::string name = it->path().filename().string();
      if (io::is_temporary_name(name)) continue;
      if (!it->is_regular_file(ec)) return false;
      if (name == "jobs.txt" || name == "experiment.sbatch") continue;
      if (name.size() < 6 || name.compare(name.size() - 5, 5, ".json") != 0) return false;
      try {
        read_run_spec(it->path());
      } catch (const std::exception&) {
        return false;
      }
      any = true;
    }
    return any && !ec;
  };
  const bool earlier = fs::is_directory(plan_dir) && !fs::exists(plan_dir / kOutputMarker) && earlier_plan(plan_dir);
  if (fs::is_directory(root) && !fs::is_empty(root) && !fs::exists(plan_dir / kOutputMarker) && !earlier && !o.force)
    throw std::invalid_argument("--out " + o.out + ": is not empty and holds no plan written by aerograd experiment (" +
                                "plan/" + kOutputMarker + "); give a new or empty directory, or --force to write the "
                                "study there anyway (what it holds is kept)");
  // The plan: one run spec a run, jobs.txt (one command a line) and, with
  // --emit slurm, experiment.sbatch; written as one directory, swapped in.
  const fs::path jobs_file = plan_dir / "jobs.txt";
  const fs::path script = plan_dir / "experiment.sbatch";
  OutputClaim claim;
  claim.kind = "plan";
  claim.command = "aerograd experiment";
  claim.option = "--out";
  std::string identity;
  for (const auto& r : runs) {
    claim.entries.insert(r.run.plan_file().substr(std::string("plan/").size()));
    identity += r.id + " " + config_hash(to_json(r.spec)) + "\n";
  }
  char plan_hash[17];
  std::snprintf(plan_hash, sizeof plan_hash, "%016llx", static_cast<unsigned long long>(nn::fnv1a64(identity)));
  claim.inputs = {{"experiment", o.name}, {"runs", runs.size()}, {"plan", std::string("fnv1a64:") + plan_hash}};
  claim.entries.insert("jobs.txt");
  if (o.emit == "slurm") claim.entries.insert("experiment.sbatch");
  claim.recognises_earlier = earlier_plan;
  claim.earlier_owns_all = true;
  OwnedOutput plan(plan_dir, claim, o.force);
  const fs::path staged = plan.staged();
  std::string jobs;
  for (const auto& r : runs) {
    const fs::path spec_file = root / r.run.plan_file();
    io::StagedDirectory::write_new_file(staged / spec_file.filename(), to_json(r.spec).dump(2) + "\n");
    jobs += shell_quote(self_exe()) + " run --spec " + shell_quote(spec_file.string()) + " --out " +
            shell_quote((root / r.id).string()) + " --checkpoint-every " + std::to_string(o.checkpoint_every) +
            (forced.count(r.id) ? " --force" : "") + "\n";
  }
  io::StagedDirectory::write_new_file(staged / jobs_file.filename(), jobs);
  if (o.emit == "slurm") {
    std::string s = "#!/usr/bin/env bash\n";
    s += "#SBATCH --job-name=aerograd-" + o.name + "\n";
    s += "#SBATCH --array=0-" + std::to_string(runs.size() - 1) + "\n";
    s += "#SBATCH --cpus-per-task=1\n";
    s += "#SBATCH --output=" + (root / "slurm-%A_%a.out").string() + "\n";
    s += "# One array task per run: task i runs line i+1 of jobs.txt. A complete run is skipped,\n";
    s += "# so resubmitting the array finishes only what is missing.\n";
    s += "set -euo pipefail\n";
    s += "line=$(sed -n \"$((SLURM_ARRAY_TASK_ID + 1))p\" " + shell_quote(jobs_file.string()) + ")\n";
    s += "eval \"$line\"\n";
    io::StagedDirectory::write_new_file(staged / script.filename(), s);
  }
  plan.commit();

  if (o.emit == "jobs") {
    std::printf("%zu runs, one command per line: %s\nrun them with: parallel -j N --joblog %s --resume < %s\n",
                runs.size(), jobs_file.c_str(), (root / "joblog.txt").c_str(), jobs_file.c_str());
    return;
  }
  if (o.emit == "slurm") {
    std::printf("%zu runs as a Slurm job array: sbatch %s\n", runs.size(), script.c_str());
    return;
  }

  std::fprintf(stderr, "experiment %s: %zu runs in %s (%d at a time)\n", o.name.c_str(), runs.size(), root.c_str(),
               o.jobs);
  if (o.jobs == 1) {
    const StopSignals signals;  // SIGTERM/SIGINT: the run in progress checkpoints, no next run starts
    for (std::size_t i = 0; i < runs.size(); ++i) {
      if (const int sig = stop_signal(); sig != 0)
        throw Interrupted(sig, "experiment " + o.name + ": stopped by " + signal_name(sig) + " before run " +
                                   std::to_string(i + 1) + " of " + std::to_string(runs.size()) +
                                   "; start it again to continue");
      RunOptions options;
      options.resume = true;  // an interrupted study continues each run where it stopped
      options.force = forced.count(runs[i].id) > 0;
      options.checkpoint_every = o.checkpoint_every;
      const bool ran = execute_run(runs[i].spec, root / runs[i].id, options);
      std::fprintf(stderr, "[%zu/%zu] %s %s\n", i + 1, runs.size(), runs[i].id.c_str(),
                   ran ? "done" : "already complete, skipped");
    }
  } else {
    const std::string cmd = "parallel --line-buffer -j " + std::to_string(o.jobs) + " --joblog " +
                            shell_quote((root / "joblog.txt").string()) + " < " + shell_quote(jobs_file.string());
    const int status = std::system(cmd.c_str());
    if (status != 0)
      throw std::runtime_error("GNU parallel reported failed runs (exit " +
                               std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : status) + "); see " +
                               (root / "joblog.txt").string());
  }
  std::printf("runs in %s\nreport: aerograd %s %s\n", root.c_str(), o.name == "safety" ? "safety-report" : "report",
              root.c_str());
}

}  // namespace

void register_experiment(CLI::App& app) {
  auto o = std::make_shared<ExperimentOptions>();
  CLI::App* cmd = app.add_subcommand("experiment", "Run (or emit) one of the paper's experiments as independent runs");
  cmd->add_option("name", o->name,
                  "main | ablation | robustness | efficiency | density | all | transfer (main's policies and A*+P "
                  "on the quadrotor, SAC retrained with domain randomisation and on the quadrotor; not in all) | "
                  "safety (SAC and PPO at tuned and tuned-lag, each also evaluated with the shield, each also "
                  "trained with the tilted rays and evaluated with and without the shield, and A*+P; ignores "
                  "--preset and --algos; not in all) | "
                  "sample_efficiency (SAC, REDQ and CrossQ at --steps, curve every --eval-every; no main runs, "
                  "not in all)")
      ->required()
      ->check(CLI::IsMember(experiment_names()));
  cmd->add_option("--out", o->out,
                  "Root directory of the study: new, empty, or this study's (its plan in OUT/plan/: the run specs, "
                  "jobs.txt, experiment.sbatch)")
      ->check(non_empty_path())
      ->capture_default_str();
  cmd->add_option("--seeds", o->seeds, "Comma-separated seeds (default: the paper's 42,123,456,789,1011)");
  cmd->add_option("--steps", o->study.steps, "Training steps per run")
      ->capture_default_str()
      ->transform(whole_number(1, static_cast<std::uint64_t>(kMaxSteps)));
  cmd->add_option("--preset", o->presets,
                  "Hyperparameter preset, or a comma list (paper,tuned): every learned run once per preset, "
                  "its id then carrying the preset (main/sac-tuned_s42; A*+P once)")
      ->capture_default_str();
  cmd->add_option("--retrain-seeds", o->retrain_seeds,
                  "transfer: comma-separated seeds SAC is retrained on (default: the first 5 of --seeds)");
  cmd->add_flag("--train-on-quadrotor", o->study.train_on_quadrotor,
                "transfer: also train SAC on the quadrotor itself on the retrain seeds (transfer/sac_quadrotor_sSEED)");
  cmd->add_option("--algos", o->algos, "Comma-separated learned agents of the main comparison (default sac,td3,ppo,dqn)");
  cmd->add_option("--set", o->study.overrides,
                  "Override a hyperparameter of one algorithm: algo.key=value, e.g. sac.auto_alpha=true (repeatable)");
  cmd->add_option("--eval-every", o->study.eval_every, "Learning-curve period in steps")
      ->capture_default_str()
      ->transform(whole_number(1, static_cast<std::uint64_t>(kMaxSteps)));
  cmd->add_option("--curve-episodes", o->study.curve_episodes, "Episodes per learning-curve point")
      ->capture_default_str()
      ->transform(whole_number(1, kMaxEpisodes));
  cmd->add_option("--eval-episodes", o->study.eval_episodes, "Final evaluation episodes (paper: 40)")
      ->capture_default_str()
      ->transform(whole_number(1, kMaxEpisodes));
  cmd->add_option("--ablation-seeds", o->study.ablation_seeds,
                  "Seeds (the first this many) trained per reduced reward mode (default: every seed)")
      ->transform(whole_number(1, static_cast<std::uint64_t>(INT32_MAX)));
  cmd->add_option("--robustness-seeds", o->study.robustness_seeds, "Seeds retrained per robustness condition")
      ->capture_default_str()
      ->transform(whole_number(1, static_cast<std::uint64_t>(INT32_MAX)));
  cmd->add_option("--density-seeds", o->study.density_seeds, "Seeds per obstacle density")
      ->capture_default_str()
      ->transform(whole_number(1, static_cast<std::uint64_t>(INT32_MAX)));
  cmd->add_option("--jobs", o->jobs, "Runs at a time, as separate processes through GNU parallel")
      ->capture_default_str()
      ->transform(whole_number(1, 1024));
  cmd->add_option("--checkpoint-every", o->checkpoint_every,
                  "Training steps between checkpoints; started again, the study resumes each incomplete run (0: none)")
      ->capture_default_str()
      ->transform(whole_number(0, static_cast<std::uint64_t>(kMaxSteps)));
  cmd->add_flag("--force", o->force,
                "Start again from the start the runs whose directory holds another configuration (their job lines "
                "carry --force), and write the plan over another one or into a directory of other files (what it "
                "holds is kept); without it such a study is refused. Never deletes another run's checkpoint");
  cmd->add_option("--emit", o->emit,
                  "Write the runs out instead: 'jobs' (OUT/plan/jobs.txt, one command per line) or 'slurm' "
                  "(OUT/plan/experiment.sbatch, a job array)")
      ->check(CLI::IsMember({"jobs", "slurm"}));
  cmd->callback([o, cmd] {
    o->seeds_given = cmd->count("--seeds") > 0;
    o->algos_given = cmd->count("--algos") > 0;
    o->retrain_seeds_given = cmd->count("--retrain-seeds") > 0;
    run_experiment(*o);
  });

  struct RunCommandOptions {
    std::string spec, out;
    bool quiet = false, force = false;
    long checkpoint_every = 10'000;
  };
  auto r = std::make_shared<RunCommandOptions>();
  CLI::App* run = app.add_subcommand("run", "Execute one run from a run-spec JSON (what experiment's jobs call)");
  run->add_option("--spec", r->spec, "Run spec JSON")->required()->check(CLI::ExistingFile);
  run->add_option("--out", r->out, "Run directory")->check(non_empty_path())->required();
  run->add_flag("--quiet", r->quiet, "No progress lines");
  run->add_flag("--force", r->force,
                "Reuse the run directory: run again from the start even if it is complete, holds another "
                "configuration or is not a run directory (never deletes another run's checkpoint)");
  run->add_option("--checkpoint-every", r->checkpoint_every,
                  "Training steps between checkpoints; an incomplete run resumes from its checkpoint (0: none)")
      ->capture_default_str()
      ->transform(whole_number(0, static_cast<std::uint64_t>(kMaxSteps)));
  run->callback([r] {
    const RunSpec spec = read_run_spec(r->spec);
    RunOptions options;
    options.force = r->force;
    options.quiet = r->quiet;
    options.resume = true;
    options.checkpoint_every = r->checkpoint_every;
    options.inputs = {{"--spec", r->spec}};
    if (!execute_run(spec, r->out, options))
      std::fprintf(stderr, "%s is complete; skipped\n", r->out.c_str());
  });
}

}  // namespace ag::apps
