// The command line: exit codes and "nothing half-written" on bad input.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;

// Runs `program` with the words of `args` as its argument vector (no shell: a path with a quote
// or a space in it stays one argument), output discarded; its exit code, or -1.
int spawn(const std::string& program, const std::string& args, const std::string& err_file = "/dev/null") {
  std::vector<std::string> words{program};
  std::istringstream in(args);
  for (std::string w; in >> w;) words.push_back(w);
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  const pid_t pid = ::fork();
  if (pid == 0) {
    const int null = ::open("/dev/null", O_WRONLY);
    const int err = ::open(err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    ::dup2(null, 1);
    ::dup2(err >= 0 ? err : null, 2);
    ::execvp(program.c_str(), argv.data());
    ::_exit(127);
  }
  int st = 0;
  if (pid < 0 || ::waitpid(pid, &st, 0) < 0) return -1;
  return WIFEXITED(st) ? WEXITSTATUS(st) : -1;
}

int run(const std::string& args) { return spawn(GDSWEEP_BINARY, args); }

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

// A mistyped command is named with the nearest one (issue 36): exit 2, "did you mean".
TEST(Cli, AMistypedCommandIsNamedWithTheNearestOne) {
  TmpDir d;
  const fs::path err = d.p / "err.txt";
  EXPECT_EQ(spawn(GDSWEEP_BINARY, "swep plan.toml -o x", err.string()), 2);
  std::ifstream in(err);
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  EXPECT_NE(text.find("\"swep\": is not a gdsweep command"), std::string::npos) << text;
  EXPECT_NE(text.find("did you mean `gdsweep sweep`"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(d.p / "x"));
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
  EXPECT_EQ(spawn("h5dump", "-d /results/eta " + out.string()), 0) << "h5dump reads it";
}

}  // namespace
