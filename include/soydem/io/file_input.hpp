// Whole-file input shared by the readers of the files a scenario is built from (the scenario
// itself, STL meshes, sphere tables) and of the files a resume reads (the checkpoint, the CSV
// series it continues): each file is read once, so that the bytes parsed are the bytes hashed
// for checkpoints, and every reader names the file and the problem the same way.
#pragma once

#include "soydem/types.hpp"

#include <cstdint>
#include <string>

namespace soydem::io {

struct FileReadLimits {
  // Refuse a pipe or socket too (a directory and a device are always refused); false lets a
  // named pipe or `<(...)` be read to its end.
  bool regular_only = false;
  // 0: no limit. A larger regular file is refused before it is read, with the message
  // "N bytes, more than the M bytes <too_large>".
  std::uintmax_t max_bytes = 0;
  std::string too_large;  // e.g. "(1 GiB) a wall mesh may have"
};

// The bytes of the file at `path`. Throws Error "<what> '<path>': <problem>", `what` naming
// the kind of file ("STL file", "sphere table", "scenario file"): "is a directory", "is a device,
// not a regular file", "is a pipe or socket, not a regular file" (regular_only), the size past
// max_bytes, "cannot open it: <the system's reason>" (No such file or directory, Permission
// denied), "read error: <reason>".
std::string read_whole_file(const std::string& path, const std::string& what, const FileReadLimits& limits = {});

// The first `bytes` bytes of the file at `path` (all of it when it is shorter; 0: none, only the
// checks and the open), for a header checked before a file is continued (a CSV series after a
// resume, which may be gigabytes). The same checks, refusals and messages as read_whole_file;
// limits.max_bytes is not applied (the file is not read whole).
std::string read_file_start(const std::string& path, const std::string& what, std::size_t bytes,
                            const FileReadLimits& limits = {});

}  // namespace soydem::io
