// Shell commands and temporary folders for the tests that run the soydem program or read
// files back with an independent reader (tests/tools/read_vtk.py).
#pragma once

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <cstdio>
#include <filesystem>
#include <string>

#include <sys/wait.h>
#include <unistd.h>

namespace soydem::testing {

struct ShellResult {
  int status = -1;     // exit status; -1 when it could not start or did not exit normally
  std::string output;  // stdout and stderr
};

inline ShellResult shell(const std::string& cmd) {
  ShellResult r;
  std::FILE* p = ::popen((cmd + " 2>&1").c_str(), "r");
  if (!p) return r;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) r.output.append(buf, n);
  const int st = ::pclose(p);
  r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
  return r;
}

// A whole file's bytes ("" when it cannot be read).
inline std::string file_text(const std::filesystem::path& p) {
  std::string text;
  if (std::FILE* f = std::fopen(p.c_str(), "rb")) {
    char buf[4096];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) text.append(buf, n);
    std::fclose(f);
  }
  return text;
}

// The output only, the exit status into `status` when given.
inline std::string shell_output(const std::string& cmd, int* status = nullptr) {
  ShellResult r = shell(cmd);
  if (status) *status = r.status;
  return std::move(r.output);
}

// The system interpreter when there is one: version-manager shims cost a second per start.
inline const std::string& python3() {
  static const std::string p = std::filesystem::exists("/usr/bin/python3") ? "/usr/bin/python3" : "python3";
  return p;
}

// A VTK file (.vtu/.vtp/.pvd) read back by the independent Python reader, as JSON.
inline nlohmann::json read_vtk(const std::filesystem::path& file) {
  const ShellResult r = shell(python3() + " '" + std::string(SOYDEM_SOURCE_DIR) + "/tests/tools/read_vtk.py' '" +
                              file.string() + "'");
  EXPECT_EQ(r.status, 0) << r.output;
  return nlohmann::json::parse(r.output, nullptr, false);
}

// An empty folder `name` under the system temporary folder (emptied if it exists).
inline std::filesystem::path fresh_dir(const std::string& name) {
  const std::filesystem::path d = std::filesystem::temp_directory_path() / name;
  std::filesystem::remove_all(d);
  std::filesystem::create_directories(d);
  return d;
}

// Fixture with a per-test folder `dir` (named after the suite, the test and the process,
// not created: the code under test must create it), removed afterwards.
class TempDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    dir = std::filesystem::temp_directory_path() / ("soydem_" + std::string(info->test_suite_name()) + "_" +
                                                    std::to_string(::getpid()) + "_" + info->name());
    std::filesystem::remove_all(dir);
  }
  void TearDown() override { std::filesystem::remove_all(dir); }
  std::filesystem::path dir;
};

}  // namespace soydem::testing
