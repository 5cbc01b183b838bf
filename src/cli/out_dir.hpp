// The output folder of a command (--out), checked before anything runs: an existing regular
// file, a folder that cannot be created or one that cannot be written is a user error naming
// the option and the path (exit status 2), not a failure after the simulation.
#pragma once

#include "soydem/types.hpp"

#include <fmt/core.h>

#include <cerrno>
#include <cstring>
#include <filesystem>
#include <string>
#include <system_error>

#include <unistd.h>

namespace soydem::cli {

// Creates `path` (and its parents) if needed. `option` names it in messages ("--out").
inline void prepare_out_dir(const std::string& path, const std::string& option = "--out") {
  namespace fs = std::filesystem;
  if (path.empty()) throw Error(fmt::format("{}: the folder name is empty", option));
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (fs::exists(st)) {
    if (!fs::is_directory(st))
      throw Error(fmt::format("{} '{}': exists and is not a folder; name a folder (it is created if missing)",
                              option, path));
  } else {
    ec.clear();
    fs::create_directories(path, ec);
    if (ec || !fs::is_directory(path))
      throw Error(fmt::format("{} '{}': cannot create the folder ({})", option, path,
                              ec ? ec.message() : std::string("not a folder afterwards")));
  }
  if (::access(path.c_str(), W_OK | X_OK) != 0)
    throw Error(fmt::format("{} '{}': cannot write into the folder ({})", option, path, std::strerror(errno)));
}

}  // namespace soydem::cli
