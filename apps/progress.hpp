#pragma once
// Progress of long work on stderr: a line redrawn in place on a terminal, and
// plain lines at most every `interval` seconds otherwise (logs, Slurm, CI).
#include <chrono>
#include <cstdio>
#include <string>
#include <unistd.h>

namespace ag::apps {

class Progress {
 public:
  Progress(std::string label, long total, double interval_seconds = 10.0)
      : label_(std::move(label)),
        total_(total),
        interval_(interval_seconds),
        tty_(::isatty(fileno(stderr)) != 0),
        start_(Clock::now()),
        last_(start_) {}

  // `done` of `total` units; `detail` is appended (e.g. "episodes 120 success 45%").
  void update(long done, const std::string& detail, bool force = false) {
    const auto now = Clock::now();
    const double since = std::chrono::duration<double>(now - last_).count();
    if (!force && since < (tty_ ? 0.25 : interval_)) return;
    last_ = now;
    const double elapsed = std::chrono::duration<double>(now - start_).count();
    const double rate = elapsed > 0 ? done / elapsed : 0;
    const double eta = rate > 0 ? (total_ - done) / rate : 0;
    char line[512];
    std::snprintf(line, sizeof line, "%s %ld/%ld (%.0f%%) %s | %.0f/s elapsed %s eta %s", label_.c_str(), done,
                  total_, total_ > 0 ? 100.0 * done / total_ : 100.0, detail.c_str(), rate,
                  clock(elapsed).c_str(), clock(eta).c_str());
    if (tty_)
      std::fprintf(stderr, "\r\033[K%s", line);
    else
      std::fprintf(stderr, "%s\n", line);
    std::fflush(stderr);
  }

  void finish(const std::string& detail) {
    update(total_, detail, true);
    if (tty_) std::fputc('\n', stderr);
  }

 private:
  using Clock = std::chrono::steady_clock;
  static std::string clock(double s) {
    char b[32];
    const long t = static_cast<long>(s + 0.5);
    std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, (t / 60) % 60, t % 60);
    return b;
  }
  std::string label_;
  long total_;
  double interval_;
  bool tty_;
  Clock::time_point start_, last_;
};

}  // namespace ag::apps
