// use_huge_pages_for_large_arrays (runner.hpp): the GLIBC_TUNABLES value it asks for, and the
// restart itself, run in a forked child of this test program: the restarted program reports its
// environment and arguments from a static initialiser (before gtest's main) and exits.
#include "soydem/runner.hpp"

#include <gtest/gtest.h>

#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

namespace {

constexpr const char* kReportVariable = "SOYDEM_TEST_HUGE_PAGES_REPORT";

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// In the restarted program: its GLIBC_TUNABLES and command line, then exit.
const bool kReportedAndExited = [] {
  const char* report = std::getenv(kReportVariable);
  if (report == nullptr) return false;
  std::string cmdline = read_file("/proc/self/cmdline");
  for (char& c : cmdline)
    if (c == '\0') c = ' ';
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  std::ofstream(report) << "restarted\n" << (tunables ? tunables : "") << "\n" << cmdline << "\n";
  std::_Exit(0);
}();

bool kernel_has_huge_pages() {
  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string mode;
  return std::getline(thp, mode) && mode.find("[never]") == std::string::npos;
}

struct Outcome {
  bool restarted = false;
  std::string tunables, cmdline;
};

// Forks; the child sets the environment, calls the function with a marker argument, and reports
// "not restarted" itself when the call returns.
Outcome run_child(const char* glibc_tunables, const char* soydem_huge_pages) {
  const std::string report =
      (std::filesystem::temp_directory_path() / ("soydem_huge_pages_" + std::to_string(getpid()) + ".txt")).string();
  std::filesystem::remove(report);
  const pid_t pid = fork();
  if (pid == 0) {
    setenv(kReportVariable, report.c_str(), 1);
    if (glibc_tunables) setenv("GLIBC_TUNABLES", glibc_tunables, 1); else unsetenv("GLIBC_TUNABLES");
    if (soydem_huge_pages) setenv("SOYDEM_HUGE_PAGES", soydem_huge_pages, 1); else unsetenv("SOYDEM_HUGE_PAGES");
    std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
    std::string marker = "--marker-argument";
    char* argv[] = {self.data(), marker.data(), nullptr};
    soydem::use_huge_pages_for_large_arrays(argv);
    const char* tunables = std::getenv("GLIBC_TUNABLES");
    std::ofstream(report) << "not restarted\n" << (tunables ? tunables : "") << "\n\n";
    std::_Exit(0);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0);
  std::istringstream in(read_file(report));
  std::filesystem::remove(report);
  Outcome o;
  std::string first;
  std::getline(in, first);
  o.restarted = first == "restarted";
  std::getline(in, o.tunables);
  std::getline(in, o.cmdline);
  return o;
}

}  // namespace

TEST(HugePages, TunableAddedToWhatIsSetUnlessTheUserChoseAlready) {
  EXPECT_EQ(soydem::tunables_with_huge_pages(""), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(soydem::tunables_with_huge_pages("glibc.malloc.arena_max=2"),
            "glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1");
  EXPECT_EQ(soydem::tunables_with_huge_pages("glibc.malloc.hugetlb=0"), "");
  EXPECT_EQ(soydem::tunables_with_huge_pages("glibc.malloc.hugetlb=1:glibc.malloc.arena_max=2"), "");
}

TEST(HugePages, ProgramRestartsOnceWithTheTunableAndItsArguments) {
  ASSERT_FALSE(kReportedAndExited);
  const Outcome o = run_child(nullptr, nullptr);
  if (!kernel_has_huge_pages()) {
    EXPECT_FALSE(o.restarted) << "no restart where the kernel has no huge pages";
    return;
  }
  ASSERT_TRUE(o.restarted);
  EXPECT_EQ(o.tunables, "glibc.malloc.hugetlb=1");
  EXPECT_NE(o.cmdline.find(" --marker-argument"), std::string::npos) << o.cmdline;
  // The user's other tunables are kept.
  const Outcome kept = run_child("glibc.malloc.arena_max=2", nullptr);
  ASSERT_TRUE(kept.restarted);
  EXPECT_EQ(kept.tunables, "glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1");
}

TEST(HugePages, NoRestartWhenTurnedOffOrChosenByTheUser) {
  const Outcome off = run_child(nullptr, "0");
  EXPECT_FALSE(off.restarted);
  EXPECT_EQ(off.tunables, "");
  const Outcome chosen = run_child("glibc.malloc.hugetlb=0", nullptr);
  EXPECT_FALSE(chosen.restarted);
  EXPECT_EQ(chosen.tunables, "glibc.malloc.hugetlb=0");
}
