#pragma once
// The files of a run directory, written so that an interrupted run never
// leaves a half-written file behind: whole files go through a temporary and
// a rename; logs are appended line by line and flushed.
//
// A run directory holds:
//   config.json          the fully resolved configuration (+ version, commit; the
//                        wall-clock timestamp is kept apart under "provenance")
//   episodes.csv         one row per finished training episode
//   curve.csv            periodic deterministic evaluations (the learning curve),
//                        then the agent's diagnostics (rl/diagnostics.hpp)
//   eval.json            the final evaluation: per-episode results and a summary
//   trajectories.csv     positions of the first evaluation episodes (for plots)
//   weights.safetensors  the trained networks
//   COMPLETE             written last; a run with it is skipped when asked again
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <string>

namespace ag::apps {

// Writes `text` to `file` atomically: file.tmp, flush and fsync, rename.
void write_file_atomic(const std::filesystem::path& file, const std::string& text);
void write_json_atomic(const std::filesystem::path& file, const nlohmann::json& j);
nlohmann::json read_json(const std::filesystem::path& file);

inline constexpr const char* kCompleteMarker = "COMPLETE";
bool run_is_complete(const std::filesystem::path& run_dir);
void mark_run_complete(const std::filesystem::path& run_dir);

// A CSV file written row by row; each row is flushed so a killed run keeps
// every finished row. Opening truncates (a fresh run) unless `append`.
class CsvLog {
 public:
  CsvLog() = default;
  CsvLog(const std::filesystem::path& file, const std::string& header, bool append = false);
  ~CsvLog();
  CsvLog(const CsvLog&) = delete;
  CsvLog& operator=(const CsvLog&) = delete;
  CsvLog(CsvLog&& other) noexcept;
  CsvLog& operator=(CsvLog&& other) noexcept;

  void row(const std::string& line);  // without the newline
  long bytes_written() const;         // the file's position, for checkpoints

 private:
  std::FILE* f_ = nullptr;
  std::filesystem::path path_;
};

// Formats a double with enough digits to round-trip (%.17g is overkill for
// logs; %.9g keeps float-precision values exact and files short).
std::string fmt(double v);

}  // namespace ag::apps
