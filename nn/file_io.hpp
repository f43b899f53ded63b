#pragma once
// Whole-file reads and crash-safe writes, shared by every file format here
// (safetensors, checkpoints, the run directory's JSON and CSV files).
#include <filesystem>
#include <string>
#include <string_view>

namespace ag::nn {

// Writes "<file>.tmp", flushes it to disk (fsync), then renames it over
// `file`: a reader sees the old file or the new one, never a part. On failure
// the temporary is removed, `file` is untouched and std::runtime_error names
// the file and the reason.
void write_file_atomic(const std::filesystem::path& file, std::string_view bytes);

// The whole file; std::runtime_error naming it when it cannot be read.
std::string read_file_bytes(const std::filesystem::path& file);

}  // namespace ag::nn
