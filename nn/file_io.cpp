#include <aerograd/nn/file_io.hpp>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>
#include <unistd.h>

namespace ag::nn {

void write_file_atomic(const std::filesystem::path& file, std::string_view bytes) {
  std::filesystem::path tmp = file;
  tmp += ".tmp";
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error(tmp.string() + ": cannot open for writing: " + std::strerror(errno));
  // fsync before the rename, so that the rename cannot expose a file whose data is still in flight.
  const bool ok = std::fwrite(bytes.data(), 1, bytes.size(), f) == bytes.size() && std::fflush(f) == 0 &&
                  ::fsync(fileno(f)) == 0;
  const int saved_errno = errno;
  if (std::fclose(f) != 0 || !ok) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error(tmp.string() + ": write failed: " + std::strerror(saved_errno));
  }
  std::error_code ec;
  std::filesystem::rename(tmp, file, ec);
  if (ec) {
    std::error_code ignored;
    std::filesystem::remove(tmp, ignored);
    throw std::runtime_error(file.string() + ": cannot rename " + tmp.string() + " over it: " + ec.message());
  }
}

namespace {

// The file's size; refuses what is not a regular file, before it is opened
// (opening a FIFO would wait for a writer).
std::uintmax_t regular_file_size(const std::filesystem::path& file) {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::file_status status = fs::status(file, ec);
  if (ec || !fs::exists(status)) throw std::runtime_error(file.string() + ": cannot open for reading");
  if (fs::is_directory(status)) throw std::runtime_error(file.string() + ": is a directory, expected a file");
  if (!fs::is_regular_file(status)) throw std::runtime_error(file.string() + ": is not a regular file");
  const std::uintmax_t size = fs::file_size(file, ec);
  if (ec) throw std::runtime_error(file.string() + ": cannot read its size: " + ec.message());
  return size;
}

std::string read_prefix(const std::filesystem::path& file, std::uintmax_t n) {
  std::FILE* f = std::fopen(file.c_str(), "rb");
  if (!f) throw std::runtime_error(file.string() + ": cannot open for reading: " + std::strerror(errno));
  std::string bytes(static_cast<std::size_t>(n), '\0');
  const std::size_t got = n ? std::fread(bytes.data(), 1, bytes.size(), f) : 0;
  const bool failed = std::ferror(f) != 0;
  std::fclose(f);
  if (failed) throw std::runtime_error(file.string() + ": read failed");
  bytes.resize(got);  // the file shrank since its size was read
  return bytes;
}

}  // namespace

std::string read_file_bytes(const std::filesystem::path& file, std::uintmax_t max_bytes) {
  const std::uintmax_t size = regular_file_size(file);
  if (size > max_bytes)
    throw std::runtime_error(file.string() + ": " + std::to_string(size) + " bytes, more than the " +
                             std::to_string(max_bytes) + " this reader accepts");
  return read_prefix(file, size);
}

std::string read_file_head(const std::filesystem::path& file, std::uintmax_t n) {
  return read_prefix(file, std::min(n, regular_file_size(file)));
}

}  // namespace ag::nn
