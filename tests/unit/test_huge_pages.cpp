// use_huge_pages_for_large_arrays (runner.hpp). This test program starts the way the soydem program
// does (SOYDEM_START_WITH_HUGE_PAGES), and the tests start it again as a child with a chosen
// environment: the child, restarted or not, reports its GLIBC_TUNABLES, command line, environment
// and OpenMP places from a static initialiser (before gtest's main) and exits.
#include "soydem/runner.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <sched.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

SOYDEM_START_WITH_HUGE_PAGES();

namespace {

constexpr const char* kReportVariable = "SOYDEM_TEST_HUGE_PAGES_REPORT";

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

// In the child: what it started with, one item a line, then exit.
const bool kReportedAndExited = [] {
  const char* report = std::getenv(kReportVariable);
  if (report == nullptr) return false;
  std::string cmdline = read_file("/proc/self/cmdline");
  for (char& c : cmdline)
    if (c == '\0') c = ' ';
  const char* tunables = std::getenv("GLIBC_TUNABLES");
  const char* kept = std::getenv("SOYDEM_TEST_KEPT");
  std::ofstream(report) << (tunables ? tunables : "") << "\n"
                        << cmdline << "\n"
                        << (kept ? kept : "") << "\n"
                        << omp_get_num_places() << "\n";
  std::_Exit(0);
}();

bool kernel_has_huge_pages() {
  std::ifstream thp("/sys/kernel/mm/transparent_hugepage/enabled");
  std::string mode;
  return std::getline(thp, mode) && mode.find("[never]") == std::string::npos;
}

// CPUs 0 and 1 both usable here (the places the check below names).
bool cpus_0_and_1_usable() {
  cpu_set_t set;
  return sched_getaffinity(0, sizeof set, &set) == 0 && CPU_ISSET(0, &set) && CPU_ISSET(1, &set);
}

struct Report {
  std::string tunables, cmdline, kept;
  int places = 0;
};

// Starts this program again with exactly `env` (plus the report's path) and a marker argument.
Report run_child(std::vector<std::string> env) {
  const std::string report =
      (std::filesystem::temp_directory_path() / ("soydem_huge_pages_" + std::to_string(getpid()) + ".txt")).string();
  std::filesystem::remove(report);
  env.push_back(std::string(kReportVariable) + "=" + report);
  const std::string self = std::filesystem::read_symlink("/proc/self/exe").string();
  const pid_t pid = fork();
  if (pid == 0) {
    std::vector<char*> envp;
    for (auto& e : env) envp.push_back(e.data());
    envp.push_back(nullptr);
    std::string arg0 = self, marker = "--marker-argument";
    char* argv[] = {arg0.data(), marker.data(), nullptr};
    execve(self.c_str(), argv, envp.data());
    std::_Exit(127);
  }
  int status = 0;
  waitpid(pid, &status, 0);
  EXPECT_TRUE(WIFEXITED(status) && WEXITSTATUS(status) == 0) << "the child did not report";
  std::istringstream in(read_file(report));
  std::filesystem::remove(report);
  Report r;
  std::string places;
  std::getline(in, r.tunables);
  std::getline(in, r.cmdline);
  std::getline(in, r.kept);
  std::getline(in, places);
  r.places = places.empty() ? 0 : std::stoi(places);
  return r;
}

}  // namespace

TEST(HugePages, TunableAddedToWhatIsSetUnlessTheUserChoseAlready) {
  EXPECT_EQ(soydem::tunables_with_huge_pages(""), "glibc.malloc.hugetlb=1");
  EXPECT_EQ(soydem::tunables_with_huge_pages("glibc.malloc.arena_max=2"),
            "glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1");
  EXPECT_EQ(soydem::tunables_with_huge_pages("glibc.malloc.hugetlb=0"), "");
  EXPECT_EQ(soydem::tunables_with_huge_pages("glibc.malloc.hugetlb=1:glibc.malloc.arena_max=2"), "");
}

TEST(HugePages, ProgramRestartsWithTheTunableItsArgumentsAndItsEnvironment) {
  ASSERT_FALSE(kReportedAndExited);
  // OpenMP's places as the benchmark sets them: a restart after OpenMP had bound the first
  // process to its first place left the restarted one a single usable CPU (two threads on one).
  const Report r = run_child({"SOYDEM_TEST_KEPT=kept", "OMP_PLACES={0},{1}", "OMP_PROC_BIND=close"});
  EXPECT_EQ(r.tunables, kernel_has_huge_pages() ? "glibc.malloc.hugetlb=1" : "");
  EXPECT_NE(r.cmdline.find(" --marker-argument"), std::string::npos) << r.cmdline;
  EXPECT_EQ(r.kept, "kept");
  if (cpus_0_and_1_usable()) EXPECT_EQ(r.places, 2);
  // The user's other tunables are kept.
  const Report kept = run_child({"GLIBC_TUNABLES=glibc.malloc.arena_max=2"});
  EXPECT_EQ(kept.tunables, kernel_has_huge_pages() ? "glibc.malloc.arena_max=2:glibc.malloc.hugetlb=1"
                                                   : "glibc.malloc.arena_max=2");
}

TEST(HugePages, NoRestartWhenTurnedOffOrChosenByTheUser) {
  EXPECT_EQ(run_child({"SOYDEM_HUGE_PAGES=0", "SOYDEM_TEST_KEPT=kept"}).tunables, "");
  EXPECT_EQ(run_child({"GLIBC_TUNABLES=glibc.malloc.hugetlb=0"}).tunables, "glibc.malloc.hugetlb=0");
}
