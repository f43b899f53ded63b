#pragma once
// Each subcommand of the `aerograd` tool lives in its own cmd_*.cpp and adds
// itself to the app here. A command reports bad input by throwing
// std::invalid_argument (or std::runtime_error for files); main() turns that
// into a one-line message and exit code 2.
#include <CLI/CLI.hpp>

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <cstdint>
#include <string>

namespace ag::apps {

// A whole number in [min, max] written as decimal digits only: no sign, no
// exponent, no hex, nothing that a conversion would wrap (-5 as a seed) or
// clamp (9223372036854775808 as a step count). The message names the value.
// The text is handed on without its leading zeros: CLI11 converts integers
// with base 0, which would read 010 as octal 8. Add it with ->transform(), not
// ->check(): CLI11 gives a check a copy of the text.
inline CLI::Validator whole_number(std::uint64_t min, std::uint64_t max) {
  const std::string range = "[" + std::to_string(min) + ", " + std::to_string(max) + "]";
  return CLI::Validator(
      [min, max, range](std::string& text) -> std::string {
        std::uint64_t v = 0;
        const char* end = text.data() + text.size();
        const auto [ptr, ec] = std::from_chars(text.data(), end, v);
        const bool digits = !text.empty() && text.find_first_not_of("0123456789") == std::string::npos;
        if (!digits || ec != std::errc() || ptr != end || v < min || v > max)
          return "'" + text + "' is not a whole number in " + range;
        text = std::to_string(v);
        return std::string();
      },
      "INT in " + range);
}

// A finite decimal number >= 0 (a noise or wind sigma): not nan, not inf,
// nothing that reads as infinity (1e999). The message names the value.
inline CLI::Validator non_negative_real() {
  return CLI::Validator(
      [](std::string& text) -> std::string {
        char* end = nullptr;
        const double v = text.empty() ? 0.0 : std::strtod(text.c_str(), &end);
        if (text.empty() || end != text.c_str() + text.size() || !std::isfinite(v) || v < 0 ||
            text.find_first_of("xX") != std::string::npos)
          return "'" + text + "' is not a finite number >= 0";
        return std::string();
      },
      "REAL >= 0");
}

// A path option's value: not empty (`--out ""` would otherwise mean the
// working directory, or the default, without a word).
inline CLI::Validator non_empty_path() {
  return CLI::Validator([](std::string& text) -> std::string { return text.empty() ? "an empty path" : ""; }, "PATH");
}

void register_replay(CLI::App& app);
void register_baseline(CLI::App& app);
void register_train(CLI::App& app);
void register_eval(CLI::App& app);
void register_experiment(CLI::App& app);  // also registers `run`
void register_report(CLI::App& app);
void register_safety_report(CLI::App& app);
void register_archive(CLI::App& app);
void register_crashes(CLI::App& app);
void register_export(CLI::App& app);

}  // namespace ag::apps
