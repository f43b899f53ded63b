#pragma once
// The one field table of a configuration. Each agent's Config lists its
// fields once, in a static `fields(config, visitor)`:
//
//   template <class Config, class V>
//   static void fields(Config& c, V& v) {
//     v.field("batch_size", c.batch_size, greater_than(0));   // a number and what it allows
//     v.field("auto_alpha", c.auto_alpha);                     // a flag (or a number without a rule)
//     v.field("hidden", c.hidden, hidden_layers());            // a list
//     v.field("init", c.init, init_names());                   // a choice among names
//     v.check(c.lo < c.hi, "lo", c.lo, "must be below hi");    // a rule between fields
//     v.section("lagrangian", c.lagrangian, [&] {              // an option off by default whose
//       v.field("cost_limit", c.cost_limit, at_least(0));      // keys a config.json holds only when
//     });                                                      // it is on
//   }
//
// A section keeps the JSON of every config without the option what it was
// before the option existed (the frozen presets, committed runs' config.json):
// its flag and its fields are written only when the flag is on, read when
// present, listed and validated always.
//
// and everything per field comes from that list: validate() (FieldValidator
// below: the first broken rule throws std::invalid_argument
// "<Config>.<field> = <value>: <what is allowed>"), the JSON keys and values
// of a run's config.json and their parsing (apps/algorithms.cpp), the key
// list of --set. A new field is its member and its line in the table, and its
// use. The table's visitors see every field of a const or a mutable config
// alike (Config is deduced as either).
#include <aerograd/nn/init.hpp>

#include <cmath>
#include <functional>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

namespace ag::rl {

// What a number field allows: ok(value), and the words that say it.
struct Rule {
  std::function<bool(double)> ok;
  std::string allowed;
};
// ">" lo, ">=" lo, "in [lo, hi]", "> 0 and finite", ">= 0 and finite", each
// with an optional note in parentheses ("(0 = off)").
Rule greater_than(double lo, const std::string& note = {});
Rule at_least(double lo, const std::string& note = {});
Rule in_range(double lo, double hi);
Rule positive_finite();
Rule non_negative_finite(const std::string& note = {});
Rule finite();
Rule rule(std::function<bool(double)> ok, std::string allowed);

// What a list field allows: each element's rule, and whether it may be empty.
struct ListRule {
  Rule element;
  bool nonempty = false;
  std::string empty_allowed;  // the message when it must not be empty
};
ListRule hidden_layers();    // at least one layer, each size > 0
ListRule positive_factors(); // empty, or each factor > 0 and finite

// The names of an enumerated field's values.
template <class E>
using EnumNames = std::vector<std::pair<E, const char*>>;
const EnumNames<nn::Init>& init_names();  // he, xavier, orthogonal, torch_default

// The text of a value in a message: std::to_string's.
template <class T>
std::string value_text(const T& v) {
  if constexpr (std::is_same_v<T, std::string>)
    return v;
  else
    return std::to_string(v);
}

// validate(): the first field that breaks its rule throws.
class FieldValidator {
 public:
  explicit FieldValidator(std::string config) : config_(std::move(config)) {}

  [[noreturn]] void fail(const std::string& field, const std::string& value, const std::string& allowed) const;

  template <class T>
  void field(const char*, const T&) {}  // a flag, or a number without a rule
  template <class T>
    requires std::is_arithmetic_v<T>
  void field(const char* name, const T& value, const Rule& rule) {
    if (rule.ok && !rule.ok(static_cast<double>(value))) fail(name, value_text(value), rule.allowed);
  }
  template <class T>
  void field(const char* name, const std::vector<T>& values, const ListRule& rule) {
    if (rule.nonempty && values.empty()) fail(name, "{}", rule.empty_allowed);
    for (std::size_t i = 0; i < values.size(); ++i)
      if (rule.element.ok && !rule.element.ok(static_cast<double>(values[i])))
        fail(std::string(name) + "[" + std::to_string(i) + "]", value_text(values[i]), rule.element.allowed);
  }
  template <class E>
  void field(const char*, const E&, const EnumNames<E>&) {}  // the JSON reader checks the name
  template <class T>
  void check(bool ok, const std::string& field, const T& value, const std::string& allowed) {
    if (!ok) fail(field, value_text(value), allowed);
  }
  template <class Body>
  void section(const char*, bool, Body&& body) {
    body();
  }

 private:
  std::string config_;
};

// Every key of the table, in its order.
class FieldNames {
 public:
  template <class T, class... Rest>
  void field(const char* name, const T&, const Rest&...) {
    names.emplace_back(name);
  }
  template <class T>
  void check(bool, const std::string&, const T&, const std::string&) {}
  template <class Body>
  void section(const char* name, bool, Body&& body) {
    names.emplace_back(name);
    body();
  }
  std::vector<std::string> names;
};

template <class Config>
void validate_fields(const Config& c, const char* config_name) {
  FieldValidator v(config_name);
  Config::fields(c, v);
}

template <class Config>
std::vector<std::string> field_names() {
  FieldNames v;
  const Config defaults{};
  Config::fields(defaults, v);
  return v.names;
}

}  // namespace ag::rl
