#pragma once
// The rule for the JSON headers of the files nn reads (safetensors weights,
// checkpoints): their own writers nest three levels deep (header -> tensor ->
// shape), so a header nested deeper than kMaxHeaderDepth, or giving one key
// twice in an object, was not written by them and is refused before it can
// overflow the stack of a recursive reader or silently keep the last of two
// tensors of one name. Internal to nn (not installed).
#include <nlohmann/json.hpp>

#include <memory>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace ag::nn::detail {

inline constexpr int kMaxHeaderDepth = 16;

// Parses `text` under the rule; std::invalid_argument names the offence.
template <class Text>
nlohmann::json parse_header_json(const Text& text) {
  auto keys = std::make_shared<std::vector<std::set<std::string>>>();
  auto limits = [keys](int depth, nlohmann::json::parse_event_t event, nlohmann::json& parsed) {
    using Event = nlohmann::json::parse_event_t;
    if ((event == Event::object_start || event == Event::array_start) && depth >= kMaxHeaderDepth)
      throw std::invalid_argument("JSON nested deeper than " + std::to_string(kMaxHeaderDepth) + " levels");
    if (event == Event::object_start) keys->emplace_back();
    if (event == Event::object_end && !keys->empty()) keys->pop_back();
    if (event == Event::key && !keys->empty() && parsed.is_string() &&
        !keys->back().insert(parsed.get<std::string>()).second)
      throw std::invalid_argument("key '" + parsed.get<std::string>() + "' appears twice in one object");
    return true;
  };
  return nlohmann::json::parse(text, limits);
}

}  // namespace ag::nn::detail
