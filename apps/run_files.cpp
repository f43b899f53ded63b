#include "run_files.hpp"

#include <nn/file_io.hpp>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace ag::apps {
namespace fs = std::filesystem;

void write_file_atomic(const fs::path& file, const std::string& text) { nn::write_file_atomic(file, text); }

void write_json_atomic(const fs::path& file, const nlohmann::json& j) { write_file_atomic(file, j.dump(2) + "\n"); }

nlohmann::json read_json(const fs::path& file) {
  std::ifstream in(file);
  if (!in) throw std::runtime_error(file.string() + ": cannot open");
  try {
    return nlohmann::json::parse(in);
  } catch (const nlohmann::json::exception& e) {  // parse errors, and numbers beyond double such as 1e999
    throw std::runtime_error(file.string() + ": not valid JSON: " + e.what());
  }
}

bool run_is_complete(const fs::path& run_dir) { return fs::exists(run_dir / kCompleteMarker); }

void mark_run_complete(const fs::path& run_dir) { write_file_atomic(run_dir / kCompleteMarker, "complete\n"); }

CsvLog::CsvLog(const fs::path& file, const std::string& header, bool append) : path_(file) {
  const bool fresh = !append || !fs::exists(file);
  f_ = std::fopen(file.c_str(), fresh ? "wb" : "ab");
  if (!f_) throw std::runtime_error(file.string() + ": cannot open for writing: " + std::strerror(errno));
  if (fresh) row(header);
}

CsvLog::~CsvLog() {
  if (f_) std::fclose(f_);
}

CsvLog::CsvLog(CsvLog&& other) noexcept : f_(other.f_), path_(std::move(other.path_)) { other.f_ = nullptr; }

CsvLog& CsvLog::operator=(CsvLog&& other) noexcept {
  if (this != &other) {
    if (f_) std::fclose(f_);
    f_ = other.f_;
    path_ = std::move(other.path_);
    other.f_ = nullptr;
  }
  return *this;
}

void CsvLog::row(const std::string& line) {
  if (!f_) throw std::logic_error("CsvLog: not open");
  if (std::fputs(line.c_str(), f_) < 0 || std::fputc('\n', f_) == EOF || std::fflush(f_) != 0)
    throw std::runtime_error(path_.string() + ": write failed");
}

long CsvLog::bytes_written() const { return f_ ? std::ftell(f_) : 0; }

std::string fmt(double v) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.9g", v);
  return buf;
}

}  // namespace ag::apps
