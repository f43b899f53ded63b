#pragma once
// Whole-file reads and crash-safe writes, shared by every file format here
// (safetensors, checkpoints, the run directory's JSON and CSV files).
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <string_view>

namespace ag::nn {

// Writes "<file>.tmp", flushes it to disk (fsync), then renames it over
// `file`: a reader sees the old file or the new one, never a part. On failure
// the temporary is removed, `file` is untouched and std::runtime_error names
// the file and the reason.
void write_file_atomic(const std::filesystem::path& file, std::string_view bytes);

// The whole file; std::runtime_error naming it when it cannot be read, when
// it is not a regular file (a directory, a FIFO, a device: "is a directory,
// expected a file"), or when it holds more than `max_bytes` (checked before
// anything is read or allocated, so that a huge file is refused instead of
// filling memory).
std::string read_file_bytes(const std::filesystem::path& file,
                            std::uintmax_t max_bytes = std::numeric_limits<std::uintmax_t>::max());

// At most the first `n` bytes of the file (fewer when it is shorter), with
// the same refusals as read_file_bytes: a reader of a header reads the header.
std::string read_file_head(const std::filesystem::path& file, std::uintmax_t n);

}  // namespace ag::nn
