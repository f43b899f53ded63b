#pragma once
// Checkpoints: a training run's whole state as named arrays of numbers, in
// one checksummed file.
//
// File layout (all integers little-endian):
//   bytes  0-7   magic "AGCKPT\0\0"
//   bytes  8-11  format version, u32 (kCheckpointVersion)
//   bytes 12-19  payload length in bytes, u64
//   bytes 20-27  FNV-1a 64 hash of the payload
//   the payload: a safetensors image (see safetensors.hpp) of the entries,
//   whose "__metadata__" holds the string entries.
// A reader checks the magic, the version, the length and the hash before it
// parses anything, so a torn, truncated or bit-flipped file is refused as a
// whole instead of half-restored.
#include <aerograd/autograd/tape.hpp>

#include <cstdint>
#include <filesystem>
#include <limits>
#include <map>
#include <span>
#include <string>
#include <string_view>

namespace ag::nn {

inline constexpr char kCheckpointMagic[8] = {'A', 'G', 'C', 'K', 'P', 'T', '\0', '\0'};
inline constexpr std::uint32_t kCheckpointVersion = 1;

enum class DType { F32, F64, I64, U64, U8 };
const char* to_string(DType d);

// Named arrays, each with a dtype and a (rows, cols) shape, plus named strings.
// Readers throw std::runtime_error naming the source file and the entry.
class StateDict {
 public:
  struct Entry {
    DType dtype = DType::F32;
    std::int64_t rows = 0, cols = 0;
    std::string bytes;  // rows * cols values in the order they were put
  };

  explicit StateDict(std::string source = "state") : source_(std::move(source)) {}

  // Copies `n = rows * cols` values under `name`; an existing name throws
  // std::invalid_argument (each piece of state has one owner).
  void put(const std::string& name, DType dtype, const void* data, std::int64_t rows, std::int64_t cols);
  // Copies the entry into `data`, which must hold exactly rows x cols values
  // of `dtype`: a missing entry, another dtype or another shape throws
  // ("entry 'actor.0.weight': expected F32 128x16, the file has F32 64x16").
  void get(const std::string& name, DType dtype, void* data, std::int64_t rows, std::int64_t cols) const;
  // The entry's shape (missing: throws).
  std::pair<std::int64_t, std::int64_t> shape(const std::string& name) const;
  bool contains(const std::string& name) const { return entries_.count(name) > 0; }

  void put_string(const std::string& key, std::string value) { strings_[key] = std::move(value); }
  const std::string& get_string(const std::string& key) const;  // missing: throws
  bool contains_string(const std::string& key) const { return strings_.count(key) > 0; }

  const std::map<std::string, Entry>& entries() const { return entries_; }
  const std::map<std::string, std::string>& strings() const { return strings_; }
  const std::string& source() const { return source_; }

  [[noreturn]] void fail(const std::string& entry, const std::string& what) const;

 private:
  std::string source_;
  std::map<std::string, Entry> entries_;
  std::map<std::string, std::string> strings_;
};

// The file image of a checkpoint, and back. parse_checkpoint refuses (with
// std::runtime_error naming `source` and the part: magic, version, length,
// checksum, header, entry) anything but a well-formed image; floating-point
// entries holding NaN or infinity are refused too.
std::string serialize_checkpoint(const StateDict& state);
StateDict parse_checkpoint(std::string_view bytes, const std::string& source);

// Atomic write (temporary file, fsync, rename): the previous checkpoint stays
// intact until the new one is complete on disk.
void save_checkpoint(const std::filesystem::path& file, const StateDict& state);
// A file of more than `max_bytes` (and a directory, a FIFO) is refused before
// it is read: a caller that knows how large its state can be passes that.
StateDict load_checkpoint(const std::filesystem::path& file,
                          std::uintmax_t max_bytes = std::numeric_limits<std::uintmax_t>::max());

// FNV-1a, 64 bit.
std::uint64_t fnv1a64(std::string_view bytes);

}  // namespace ag::nn
