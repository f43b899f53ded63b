#pragma once
// Input checks shared by the statistics functions. Each throws
// std::invalid_argument with a message of the form
// "<function>: <what> <problem>; <what is allowed>".
#include <cstddef>
#include <span>
#include <string_view>

namespace ag::stats::detail {

// Rejects NaN and infinities: a single one silently poisons every mean and
// p-value downstream.
void require_finite(std::span<const double> values, std::string_view what, std::string_view where);

// Rejects samples shorter than `minimum`; `reason` says what needs them.
void require_size(std::span<const double> values, std::size_t minimum, std::string_view what,
                  std::string_view where, std::string_view reason);

// Both of the above, the usual pair for a sample.
void require_sample(std::span<const double> values, std::size_t minimum, std::string_view what,
                    std::string_view where, std::string_view reason);

// Rejects a level (alpha, confidence) outside the open interval (0, 1).
void require_open_unit(double value, std::string_view name, std::string_view where);

}  // namespace ag::stats::detail
