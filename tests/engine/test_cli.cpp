// The command line: exit codes and "nothing half-written" on bad input.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>

namespace {

namespace fs = std::filesystem;

int run(const std::string& args) {
  const int st = std::system((std::string(GDSWEEP_BINARY) + " " + args + " >/dev/null 2>&1").c_str());
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

struct TmpDir {
  fs::path p = fs::temp_directory_path() / ("gdsweep_cli_" + std::to_string(::getpid()));
  TmpDir() { fs::create_directories(p); }
  ~TmpDir() { fs::remove_all(p); }
};

TEST(Cli, VersionAndHelp) {
  EXPECT_EQ(run("--version"), 0);
  EXPECT_EQ(run("--help"), 0);
  EXPECT_EQ(run("run --help"), 0);
}

TEST(Cli, BadInputExitsTwoAndWritesNothing) {
  TmpDir d;
  const fs::path out = d.p / "out.h5";
  std::ofstream(d.p / "bad.toml") << "[contact]\nmuu = 0.3\n";
  EXPECT_EQ(run("run " + (d.p / "bad.toml").string() + " -o " + out.string()), 2);
  EXPECT_EQ(run("run " + (d.p / "missing.toml").string() + " -o " + out.string()), 2);
  EXPECT_EQ(run("run flat -o " + out.string() + " --set time.dt=-1"), 2);
  EXPECT_EQ(run("run flat -o " + out.string() + " --set nonsense"), 2);
  EXPECT_EQ(run("run flat -o /nonexistent-dir/out.h5"), 2);
  EXPECT_EQ(run("run flat"), 2) << "missing -o";
  EXPECT_EQ(run("frobnicate"), 2);
  EXPECT_FALSE(fs::exists(out));
  for (const auto& e : fs::directory_iterator(d.p)) EXPECT_EQ(e.path().filename(), "bad.toml") << "left behind: " << e.path();
}

TEST(Cli, ExistingOutputIsNotOverwrittenWithoutForce) {
  TmpDir d;
  const fs::path out = d.p / "out.h5";
  std::ofstream(out) << "precious";
  EXPECT_EQ(run("run flat -o " + out.string()), 2);
  std::ifstream in(out);
  std::string s;
  in >> s;
  EXPECT_EQ(s, "precious");
}

TEST(Cli, ShortRunWritesAReadableFile) {
  TmpDir d;
  const fs::path out = d.p / "run.h5";
  EXPECT_EQ(run("run flat -q -o " + out.string() +
                " --set particles.count=30 --set time.dt=5e-7 --set time.duration=0.2 --set time.transient=0.1"),
            0);
  EXPECT_TRUE(fs::exists(out));
  EXPECT_EQ(std::system(("h5dump -d /results/eta " + out.string() + " >/dev/null 2>&1").c_str()), 0) << "h5dump reads it";
}

}  // namespace
