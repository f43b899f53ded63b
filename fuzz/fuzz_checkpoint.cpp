// libFuzzer target: the checkpoint reader (nn/checkpoint.hpp parse_checkpoint).
//
// Each input is parsed twice: as it is, which exercises the prefix checks
// (magic, version, length, checksum), and with its length and checksum
// fields rewritten to match its payload, without which almost no mutation
// would get past the checksum to the header and entry parser.
#include "fuzz_support.hpp"

#include <aerograd/nn/checkpoint.hpp>

#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <string_view>

namespace {

constexpr std::size_t kPrefixBytes = 28;  // magic 8, version 4, length 8, hash 8

// What parse_checkpoint accepts, serialize_checkpoint writes back to a file
// that parses to the same state.
void check(std::string_view bytes) {
  ag::nn::StateDict state;
  if (!ag::fuzz::accepted([&] { state = ag::nn::parse_checkpoint(bytes, "fuzz input"); })) return;
  for (const auto& [name, entry] : state.entries()) {
    const std::size_t value_bytes = entry.dtype == ag::nn::DType::F32 ? 4 : entry.dtype == ag::nn::DType::U8 ? 1 : 8;
    ag::fuzz::require(entry.rows >= 0 && entry.cols >= 0 &&
                          entry.bytes.size() == static_cast<std::size_t>(entry.rows * entry.cols) * value_bytes,
                      "an accepted entry holds rows x cols values of its dtype");
  }
  ag::nn::StateDict reread;
  ag::fuzz::require(ag::fuzz::accepted([&] {
                      reread = ag::nn::parse_checkpoint(ag::nn::serialize_checkpoint(state), "rewritten");
                    }),
                    "an accepted checkpoint, written again, parses");
  bool same = reread.strings() == state.strings() && reread.entries().size() == state.entries().size();
  for (const auto& [name, entry] : state.entries()) {
    const auto it = reread.entries().find(name);
    same = same && it != reread.entries().end() && it->second.dtype == entry.dtype && it->second.rows == entry.rows &&
           it->second.cols == entry.cols && it->second.bytes == entry.bytes;
  }
  ag::fuzz::require(same, "an accepted checkpoint, written again, parses to the same state");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  check(bytes);
  if (size >= kPrefixBytes) {
    std::string repaired(bytes);
    const std::string_view payload = std::string_view(repaired).substr(kPrefixBytes);
    const std::uint64_t length = payload.size(), hash = ag::nn::fnv1a64(payload);
    std::memcpy(repaired.data() + 12, &length, 8);
    std::memcpy(repaired.data() + 20, &hash, 8);
    check(repaired);
  }
  return 0;
}
