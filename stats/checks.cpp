#include <aerograd/stats/checks.hpp>

#include <cmath>
#include <sstream>
#include <stdexcept>
#include <string>

namespace ag::stats::detail {

void require_finite(std::span<const double> values, std::string_view what, std::string_view where) {
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!std::isfinite(values[i])) {
      std::ostringstream msg;
      msg << where << ": " << what << " holds " << (std::isnan(values[i]) ? "NaN" : "an infinite value")
          << " at index " << i << "; only finite values are allowed";
      throw std::invalid_argument(msg.str());
    }
  }
}

void require_size(std::span<const double> values, std::size_t minimum, std::string_view what,
                  std::string_view where, std::string_view reason) {
  if (values.size() < minimum) {
    std::ostringstream msg;
    msg << where << ": " << what << " has " << values.size() << (values.size() == 1 ? " value" : " values")
        << "; at least " << minimum << " are needed (" << reason << ")";
    throw std::invalid_argument(msg.str());
  }
}

void require_sample(std::span<const double> values, std::size_t minimum, std::string_view what,
                    std::string_view where, std::string_view reason) {
  require_size(values, minimum, what, where, reason);
  require_finite(values, what, where);
}

void require_open_unit(double value, std::string_view name, std::string_view where) {
  if (!(value > 0.0 && value < 1.0)) {  // also catches NaN
    std::ostringstream msg;
    msg << where << ": " << name << " = " << value << " is outside the open interval (0, 1)";
    throw std::invalid_argument(msg.str());
  }
}

}  // namespace ag::stats::detail
