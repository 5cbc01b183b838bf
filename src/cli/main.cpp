// soydem command-line entry point: collects the registered sub-commands and turns
// user errors into "error: ..." with exit status 2 (docs/running.md).
#include "cli/commands.hpp"
#include "soydem/runner.hpp"
#include "soydem/io/text.hpp"
#include "soydem/types.hpp"

#include <fmt/core.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <exception>
#include <new>

#include <sys/stat.h>
#include <unistd.h>

namespace soydem::cli {

std::vector<std::pair<std::string, CommandSetup>>& command_registry() {
  static std::vector<std::pair<std::string, CommandSetup>> registry;
  return registry;
}

CommandRegistrar::CommandRegistrar(std::string sort_key, CommandSetup setup) {
  command_registry().emplace_back(std::move(sort_key), std::move(setup));
}

namespace {

// A pipe whose reader has gone (`soydem run ... | head`), or a stream that cannot take more (a
// full disk, /dev/full): fmt::print turns a failed write into an exception that would end the
// run without its results (and a failed "error: ..." line into a crash). Standard output and
// standard error, when they are not a terminal, are therefore replaced by streams that write
// to the same descriptor and drop what cannot be written; standard output remembers why, and
// the program says so at the end (write_failure_of_stdout).
struct OutputStream {
  int fd;
  bool reader_gone = false;  // EPIPE: nobody reads any more, not an error
  int failed = 0;            // errno of the first other failed write, 0: none
};

OutputStream g_streams[2] = {{1}, {2}};

ssize_t tolerant_write(void* cookie, const char* buf, size_t n) {
  auto* s = static_cast<OutputStream*>(cookie);
  size_t done = 0;
  while (!s->reader_gone && s->failed == 0 && done < n) {
    const ssize_t w = ::write(s->fd, buf + done, n - done);
    if (w >= 0) {
      done += static_cast<size_t>(w);
    } else if (errno == EPIPE) {
      s->reader_gone = true;
    } else if (errno != EINTR && errno != EAGAIN) {
      s->failed = errno;
    }
  }
  return static_cast<ssize_t>(n);
}

std::FILE* tolerate_write_failures(std::FILE* f, bool unbuffered) {
  const int fd = fileno(f);
  if (fd < 0 || ::isatty(fd)) return f;  // a terminal keeps its stream (line buffering, isatty)
  struct stat st {};
  if (::fstat(fd, &st) != 0) return f;
  OutputStream* s = fd == 1 ? &g_streams[0] : fd == 2 ? &g_streams[1] : nullptr;
  if (!s) return f;
  cookie_io_functions_t io{};
  io.write = tolerant_write;
  std::FILE* g = ::fopencookie(s, "w", io);
  if (!g) return f;
  if (unbuffered) std::setvbuf(g, nullptr, _IONBF, 0);
  return g;
}

// After the command: what standard output could not take (0: all of it, or a closed pipe).
int write_failure_of_stdout() {
  std::fflush(stdout);
  return g_streams[0].failed;
}

// The names of the sub-commands, for the message about an unknown one.
std::string command_list(const CLI::App& app) {
  std::string names;
  for (const CLI::App* sub : app.get_subcommands([](const CLI::App*) { return true; }))
    names += (names.empty() ? "" : ", ") + sub->get_name();
  return names;
}

// CLI11's parse errors (a value that does not convert, a value out of range, an unknown option
// or command, a missing argument) as one "error: ..." line with exit status 2.
int parse_error(const CLI::App& app, const CLI::ParseError& e, int argc, char** argv) {
  const std::string name = e.get_name();
  if (name == "RuntimeError" || name == "CallForHelp" || name == "CallForAllHelp" || name == "CallForVersion")
    return app.exit(e);
  std::fflush(stdout);
  const std::vector<CLI::App*> parsed = app.get_subcommands();
  if (parsed.empty()) {
    // No command was recognised: the first word that is not an option names the unknown one.
    for (int i = 1; i < argc; ++i) {
      if (argv[i][0] == '-') continue;
      fmt::print(stderr, "error: unknown command '{}'; the commands are: {} (see soydem --help)\n", shown(argv[i]),
                 command_list(app));
      return 2;
    }
    fmt::print(stderr, "error: name a command: {} (see soydem --help)\n", command_list(app));
    return 2;
  }
  const std::string cmd = parsed.back()->get_name();
  fmt::print(stderr, "error: soydem {}: {} (see soydem {} --help)\n", cmd, e.what(), cmd);
  return 2;
}

}  // namespace
}  // namespace soydem::cli

SOYDEM_START_WITH_HUGE_PAGES();

int main(int argc, char** argv) {
  // A closed output pipe or a full disk must not kill a run (and lose its results): writes to
  // it fail instead, and the streams below drop them.
  std::signal(SIGPIPE, SIG_IGN);
  stdout = soydem::cli::tolerate_write_failures(stdout, false);
  stderr = soydem::cli::tolerate_write_failures(stderr, true);
  soydem::return_freed_memory_promptly();
  CLI::App app{"soydem - discrete element simulation of soybean seeds and other grains"};
  app.set_version_flag("--version", std::string("soydem ") + SOYDEM_VERSION);
  app.require_subcommand(1);
  auto& registry = soydem::cli::command_registry();
  std::sort(registry.begin(), registry.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  for (auto& [key, setup] : registry) setup(app);
  int status = 0;
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    status = soydem::cli::parse_error(app, e, argc, argv);
  } catch (const soydem::StoppedBySignal& e) {
    // A rig's run stopped by SIGINT/SIGTERM (its summary.json written): as soydem run, 128 + signal.
    std::fflush(stdout);
    fmt::print(stderr, "soydem: {}\n", e.what());
    status = 128 + e.signal();
  } catch (const soydem::Error& e) {
    std::fflush(stdout);
    fmt::print(stderr, "error: {}\n", e.what());
    status = 2;
  } catch (const std::bad_alloc&) {
    // Where the run and the loader did not say what they were doing (a rig, a model build).
    std::fflush(stdout);
    fmt::print(stderr, "error: out of memory: the problem is too large for this machine's memory\n");
    status = 2;
  } catch (const std::exception& e) {
    std::fflush(stdout);
    fmt::print(stderr, "internal error: {}\n", e.what());
    status = 3;
  }
  if (const int err = soydem::cli::write_failure_of_stdout(); err != 0) {
    fmt::print(stderr,
               "error: cannot write to standard output: {}; what the command printed there is lost (the files it "
               "wrote, such as summary.json, are complete)\n",
               std::strerror(err));
    if (status == 0) status = 2;
  }
  return status;
}
