#include "soydem/io/file_input.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cerrno>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <memory>

namespace soydem::io {

namespace {

// Both readers: the checks before the open, the open, then up to `at_most` bytes (all: npos).
std::string read_file(const std::string& path, const std::string& what, const FileReadLimits& limits,
                      std::size_t at_most) {
  namespace fs = std::filesystem;
  auto fail = [&](const std::string& problem) { return Error(fmt::format("{} '{}': {}", what, path, problem)); };
  // A directory gives a stream error deep in the library and a device (/dev/zero, /dev/urandom)
  // never ends: both are refused before reading. A missing file is left to the open below,
  // which says why it cannot be opened.
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  std::uintmax_t size = 0;
  if (!ec && fs::exists(st)) {
    if (fs::is_directory(st)) throw fail("is a directory");
    if (fs::is_character_file(st) || fs::is_block_file(st)) throw fail("is a device, not a regular file");
    if (limits.regular_only && !fs::is_regular_file(st)) throw fail("is a pipe or socket, not a regular file");
    if (fs::is_regular_file(st)) size = fs::file_size(path, ec);
    if (ec) size = 0;
    if (at_most == std::string::npos && limits.max_bytes > 0 && size > limits.max_bytes)
      throw fail(fmt::format("{} bytes, more than the {} bytes {}", size, limits.max_bytes, limits.too_large));
  }
  const std::unique_ptr<std::FILE, int (*)(std::FILE*)> f(std::fopen(path.c_str(), "rb"), &std::fclose);
  if (!f) throw fail(fmt::format("cannot open it: {}", std::strerror(errno)));
  std::string data;
  data.reserve(std::min<std::uintmax_t>(size, at_most));
  char buf[1 << 16];
  for (std::size_t n; data.size() < at_most &&
                      (n = std::fread(buf, 1, std::min(sizeof buf, at_most - data.size()), f.get())) > 0;)
    data.append(buf, n);
  if (std::ferror(f.get())) throw fail(fmt::format("read error: {}", std::strerror(errno)));
  return data;
}

}  // namespace

std::string read_whole_file(const std::string& path, const std::string& what, const FileReadLimits& limits) {
  return read_file(path, what, limits, std::string::npos);
}

std::string read_file_start(const std::string& path, const std::string& what, std::size_t bytes,
                            const FileReadLimits& limits) {
  return read_file(path, what, limits, bytes);
}

}  // namespace soydem::io
