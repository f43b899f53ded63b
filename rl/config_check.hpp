#pragma once
// The checks behind every agent's Config::validate(), so that each bad field
// is reported the same way: std::invalid_argument with
// "<Config>.<field> = <value>: <what is allowed>".
#include <stdexcept>
#include <string>
#include <vector>

namespace ag::rl {

class FieldCheck {
 public:
  explicit FieldCheck(const char* config) : config_(config) {}

  [[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& allowed) const {
    throw std::invalid_argument(config_ + "." + field + " = " + value + ": " + allowed);
  }

  // Throws unless `ok`; `value` is the field's value as the message shows it.
  template <class V>
  void require(bool ok, const char* field, const V& value, const char* allowed) const {
    if (!ok) fail(field, text(value), allowed);
  }

  // At least one hidden layer, every size > 0.
  void hidden_layers(const std::vector<int>& hidden) const {
    if (hidden.empty()) fail("hidden", "{}", "needs at least one hidden layer");
    for (std::size_t i = 0; i < hidden.size(); ++i)
      if (hidden[i] <= 0) fail("hidden[" + std::to_string(i) + "]", std::to_string(hidden[i]), "must be > 0");
  }

 private:
  static std::string text(const std::string& v) { return v; }
  template <class V>
  static std::string text(const V& v) {
    return std::to_string(v);
  }

  std::string config_;
};

}  // namespace ag::rl
