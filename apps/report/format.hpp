#pragma once
// How the report writes a number in its markdown, shared by the renderers
// (render.hpp) so that a table and its note print a value alike. The claims
// table words its cells itself (claims.cpp), with the same rules.
#include "report/analysis.hpp"
#include "report/paper.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstdio>
#include <string>
#include <vector>

namespace ag::apps::report::format {

inline constexpr const char* kDash = "—";

inline std::string printf_string(const char* format, double v) {
  char buf[64];
  std::snprintf(buf, sizeof buf, format, v);
  return buf;
}

inline std::string f1(double v) { return std::isfinite(v) ? printf_string("%.1f", v) : kDash; }
inline std::string f3(double v) { return std::isfinite(v) ? printf_string("%.3f", v) : kDash; }
inline std::string signed1(double v) { return std::isfinite(v) ? printf_string("%+.1f", v) : kDash; }
inline std::string p_text(double p) {
  if (!std::isfinite(p)) return kDash;
  return p < 0.001 ? printf_string("%.2e", p) : printf_string("%.4f", p);
}
inline std::string steps_text(double v) { return std::isfinite(v) ? printf_string("%.0f", v) : kDash; }

// "[lower, upper]". Appended rather than "[" + ...: GCC 12 warns falsely
// (-Wrestrict) on a literal + a temporary string where it inlines one.
inline std::string interval(const std::string& lower, const std::string& upper) {
  std::string s = "[";
  s.append(lower).append(", ").append(upper).append("]");
  return s;
}

// "mean ± sd" over runs; the mean alone for one run; a dash for none.
inline std::string pm(const Stat& s, std::string (*f)(double) = f1) {
  if (s.n == 0) return kDash;
  if (s.n == 1) return f(s.mean) + " (1 run)";
  return f(s.mean) + " ± " + f(s.sd);
}
inline std::string pm(const paper::MeanSd& m) { return f1(m.mean) + " ± " + f1(m.sd); }

// A cell `measured (paper)`, or the measured value alone when the paper has none.
inline std::string with_paper(const std::string& measured, const std::string& claimed) {
  return claimed.empty() ? measured : measured + " (" + claimed + ")";
}

// A JSON number, null for NaN or infinity.
inline nlohmann::json num(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }

class MarkdownTable {
 public:
  explicit MarkdownTable(std::vector<std::string> header) : header_(std::move(header)) {}
  void row(std::vector<std::string> cells) { rows_.push_back(std::move(cells)); }
  bool empty() const { return rows_.empty(); }
  std::string str() const {
    std::string s = line(header_);
    std::vector<std::string> rule(header_.size(), "---");
    s += line(rule);
    for (const auto& r : rows_) s += line(r);
    return s;
  }

 private:
  static std::string line(const std::vector<std::string>& cells) {
    std::string s = "|";
    for (const auto& c : cells) s += " " + c + " |";
    return s + "\n";
  }
  std::vector<std::string> header_;
  std::vector<std::vector<std::string>> rows_;
};

// "42, 123, 456", or "none".
inline std::string seeds_text(const std::set<std::uint64_t>& seeds) {
  std::string s;
  for (auto x : seeds) s += (s.empty() ? "" : ", ") + std::to_string(x);
  return s.empty() ? "none" : s;
}

}  // namespace ag::apps::report::format
