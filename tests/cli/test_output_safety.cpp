// Outputs that cannot destroy data, end to end: -o/--json equal to an input (through
// symlinks, hard links, other spellings, companion data files), read-only files, modes
// kept, symlinks written through, temporaries removed on SIGINT/SIGTERM/SIGHUP, long
// output names; and the CLI conventions (global options anywhere, --version, unknown
// subcommands, help footers, warnings for options that do nothing, "-" for metrics that
// do not apply).
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "util/process.h"

extern char** environ;

namespace voxmesh {
namespace {

namespace fs = std::filesystem;
using testutil::read_file;
using testutil::run_process;
using testutil::run_voxmesh;
using testutil::TempDir;
using testutil::write_file;

int count_lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

mode_t mode_of(const std::string& path) {
  struct stat st;
  EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
  return st.st_mode & 07777;
}

// One 8 mm phantom (as .v, .hdr/.img, .mhd/.raw, .nhdr/.raw) and a hex mesh of it,
// shared by the suite; each test copies what it will try to overwrite.
class OutputSafety : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    for (const char* name : {"ph.v", "ph.hdr", "ph.mhd", "ph.nhdr", "ph.nii.gz"}) {
      auto r = run_voxmesh({"phantom", "sphere4", "-o", dir_->file(name), "--voxel", "8"});
      ASSERT_EQ(r.exit_code, 0) << r.err;
    }
    auto r = run_voxmesh({"mesh", dir_->file("ph.v"), "-o", dir_->file("ph.vtu"), "--quiet"});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() { delete dir_; }
  static std::string shared(const std::string& name) { return dir_->file(name); }
  // Copies shared files into `t` (with the companions ITK wrote beside them).
  static void copy_in(const TempDir& t, const std::vector<std::string>& names) {
    for (const auto& n : names) fs::copy_file(shared(n), t.file(n));
  }
  static TempDir* dir_;
};
TempDir* OutputSafety::dir_ = nullptr;

// Every writing subcommand, with the output that would replace its input.
struct SameFileCase {
  const char* name;
  std::vector<std::string> inputs;  // copied into the test directory
  // Arguments; "@X" is replaced by the test directory's path of X.
  std::vector<std::string> args;
  std::string input_named;  // the input the message must name
};

std::vector<std::string> expand(const TempDir& t, const std::vector<std::string>& args) {
  std::vector<std::string> out;
  for (const auto& a : args) out.push_back(a[0] == '@' ? t.file(a.substr(1)) : a);
  return out;
}

class OutputEqualsInput : public OutputSafety,
                          public ::testing::WithParamInterface<SameFileCase> {};

TEST_P(OutputEqualsInput, RefusedBeforeAnyWorkNamingBothWithExit2) {
  const SameFileCase& c = GetParam();
  TempDir t;
  copy_in(t, c.inputs);
  // Links to the inputs: a symlink and a hard link, used through "@sym:" / "@hard:".
  fs::create_symlink(c.inputs[0], t.file("sym_" + c.inputs[0]));
  fs::create_hard_link(t.file(c.inputs[0]), t.file("hard_" + c.inputs[0]));
  const auto before = t.listing();
  std::vector<std::string> contents;
  for (const auto& n : before) {
    contents.push_back(fs::is_regular_file(t.file(n)) ? read_file(t.file(n)) : "");
  }
  // The output spelt as the colliding file itself, relative with "./" from the test
  // directory, and (for the first input) through a symlink and a hard link.
  const std::string target = c.args.back().substr(1);  // "@name" of the colliding output
  std::vector<std::string> spellings = {"@" + target, "./" + target};
  if (target == c.inputs[0]) {
    spellings.push_back("@sym_" + target);
    spellings.push_back("@hard_" + target);
  }
  const fs::path cwd = fs::current_path();
  fs::current_path(t.path());
  for (const auto& spelling : spellings) {
    std::vector<std::string> args = c.args;
    args.back() = spelling;
    auto r = run_voxmesh(expand(t, args));
    EXPECT_EQ(r.exit_code, 2) << c.name << " " << spelling << "\n" << r.out << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_EQ(r.err.rfind("voxmesh: error: ", 0), 0u) << r.err;
    EXPECT_NE(r.err.find("same file"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(c.input_named), std::string::npos) << r.err;
    EXPECT_TRUE(r.out.empty()) << r.out;  // nothing done
  }
  fs::current_path(cwd);
  EXPECT_EQ(t.listing(), before);
  for (std::size_t i = 0; i < before.size(); ++i) {
    if (fs::is_regular_file(t.file(before[i]))) {
      EXPECT_EQ(read_file(t.file(before[i])), contents[i]);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(
    Subcommands, OutputEqualsInput,
    ::testing::Values(
        SameFileCase{"MeshOutput", {"ph.v"}, {"mesh", "@ph.v", "-o", "@ph.v"}, "ph.v"},
        SameFileCase{
            "MeshJson", {"ph.v"}, {"mesh", "@ph.v", "-o", "@m.vtu", "--json", "@ph.v"}, "ph.v"},
        SameFileCase{
            "SurfaceOutput", {"ph.vtu"}, {"surface", "@ph.vtu", "-o", "@ph.vtu"}, "ph.vtu"},
        SameFileCase{"SurfaceJson",
                     {"ph.vtu"},
                     {"surface", "@ph.vtu", "-o", "@s.stl", "--json", "@ph.vtu"},
                     "ph.vtu"},
        SameFileCase{
            "CheckJsonMesh", {"ph.vtu"}, {"check", "@ph.vtu", "--json", "@ph.vtu"}, "ph.vtu"},
        SameFileCase{"CheckJsonImage",
                     {"ph.v", "ph.vtu"},
                     {"check", "@ph.vtu", "--image", "@ph.v", "--json", "@ph.v"},
                     "ph.v"},
        SameFileCase{
            "InfoJson", {"ph.nii.gz"}, {"info", "@ph.nii.gz", "--json", "@ph.nii.gz"}, "ph.nii.gz"},
        // Companion data files of detached headers.
        SameFileCase{"InfoJsonAnalyzeImg",
                     {"ph.hdr", "ph.img"},
                     {"info", "@ph.hdr", "--json", "@ph.img"},
                     "ph.hdr"},
        SameFileCase{"InfoJsonAnalyzeHdr",
                     {"ph.img", "ph.hdr"},
                     {"info", "@ph.img", "--json", "@ph.hdr"},
                     "ph.img"},
        SameFileCase{"InfoJsonMetaRaw",
                     {"ph.mhd", "ph.raw"},
                     {"info", "@ph.mhd", "--json", "@ph.raw"},
                     "ph.mhd"},
        SameFileCase{"MeshJsonNrrdData",
                     {"ph.nhdr", "ph.raw"},
                     {"mesh", "@ph.nhdr", "-o", "@m.vtu", "--json", "@ph.raw"},
                     "ph.nhdr"}),
    [](const ::testing::TestParamInfo<SameFileCase>& info) {
      return std::string(info.param.name);
    });

TEST_F(OutputSafety, JsonEqualToTheMeshOutputIsRefused) {
  TempDir t;
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"mesh", shared("ph.v"), "-o", t.file("m.vtu"), "--json", t.file("m.vtu")},
           {"mesh", shared("ph.v"), "-o", t.file("m.vtu"), "--json", t.path() + "/./m.vtu"},
           {"surface", shared("ph.vtu"), "-o", t.file("s.obj"), "--json", t.file("s.obj")}}) {
    auto r = run_voxmesh(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_NE(r.err.find("--json"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("is the same file as -o"), std::string::npos) << r.err;
  }
  EXPECT_TRUE(t.listing().empty());
}

TEST_F(OutputSafety, ReadOnlyOutputsAreRefusedAndKept) {
  TempDir t;
  struct Case {
    std::vector<std::string> args;
    std::string output;
  };
  const std::vector<Case> cases = {
      {{"mesh", shared("ph.v"), "-o", t.file("ro.vtu")}, t.file("ro.vtu")},
      {{"mesh", shared("ph.v"), "-o", t.file("m.msh"), "--json", t.file("ro.json")},
       t.file("ro.json")},
      {{"phantom", "sphere4", "-o", t.file("ro.nii.gz"), "--voxel", "8"}, t.file("ro.nii.gz")},
      {{"info", shared("ph.v"), "--json", t.file("ro.json")}, t.file("ro.json")},
      {{"surface", shared("ph.vtu"), "-o", t.file("ro.stl")}, t.file("ro.stl")},
      {{"check", shared("ph.vtu"), "--json", t.file("ro.json")}, t.file("ro.json")}};
  for (const auto& c : cases) {
    if (!fs::exists(c.output)) std::ofstream(c.output) << "precious";
    ASSERT_EQ(::chmod(c.output.c_str(), 0444), 0);
    auto r = run_voxmesh(c.args);
    EXPECT_EQ(r.exit_code, 1) << c.args[0] << " " << r.out << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find("read-only (mode 0444)"), std::string::npos) << r.err;
    EXPECT_EQ(read_file(c.output), "precious");
    EXPECT_EQ(mode_of(c.output), 0444u);
  }
  EXPECT_EQ(t.listing(), (std::vector<std::string>{"ro.json", "ro.nii.gz", "ro.stl", "ro.vtu"}));
}

TEST_F(OutputSafety, ReplacedOutputsKeepModeAndOwner) {
  TempDir t;
  const bool root = ::geteuid() == 0;
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> files;  // existing before, with their companions
  };
  const std::vector<Case> cases = {
      {{"mesh", shared("ph.v"), "-o", t.file("m.inp")}, {t.file("m.inp")}},
      {{"mesh", shared("ph.v"), "-o", t.file("m.vtu"), "--json", t.file("m.json")},
       {t.file("m.vtu"), t.file("m.json")}},
      {{"phantom", "sphere4", "-o", t.file("p.hdr"), "--voxel", "8"},
       {t.file("p.hdr"), t.file("p.img")}},
      {{"surface", shared("ph.vtu"), "-o", t.file("s.vtk")}, {t.file("s.vtk")}}};
  mode_t mode = 0600;
  for (const auto& c : cases) {
    for (const auto& f : c.files) {
      std::ofstream(f) << "old";
      ASSERT_EQ(::chmod(f.c_str(), mode), 0);
      if (root) {
        ASSERT_EQ(::chown(f.c_str(), 4321, 8765), 0);
      }
    }
    auto r = run_voxmesh(c.args);
    ASSERT_EQ(r.exit_code, 0) << r.err;
    for (const auto& f : c.files) {
      EXPECT_NE(read_file(f), "old") << f;
      EXPECT_EQ(mode_of(f), mode) << f;
      struct stat st;
      ASSERT_EQ(::stat(f.c_str(), &st), 0);
      if (root) {
        EXPECT_EQ(st.st_uid, 4321u) << f;
        EXPECT_EQ(st.st_gid, 8765u) << f;
      }
    }
    mode = mode == 0600 ? 0640 : 0664;
  }
}

TEST_F(OutputSafety, SymlinkedOutputsAreWrittenThrough) {
  TempDir t;
  fs::create_directory(t.file("store"));
  std::ofstream(t.file("store/m.vtu")) << "old";
  std::ofstream(t.file("store/r.json")) << "old";
  fs::create_symlink("store/m.vtu", t.file("m.vtu"));
  fs::create_symlink(t.file("store/r.json"), t.file("r.json"));
  auto r = run_voxmesh({"mesh", shared("ph.v"), "-o", t.file("m.vtu"), "--json", t.file("r.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(fs::is_symlink(t.file("m.vtu")));
  EXPECT_TRUE(fs::is_symlink(t.file("r.json")));
  EXPECT_EQ(nlohmann::json::parse(read_file(t.file("store/r.json")))["element"], "hex");
  auto c = run_voxmesh({"check", t.file("m.vtu"), "--image", shared("ph.v")});
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
  // A symlink to nothing is refused, and nothing is created at its target.
  fs::create_symlink("store/none.vtu", t.file("dangling.vtu"));
  auto d = run_voxmesh({"mesh", shared("ph.v"), "-o", t.file("dangling.vtu")});
  EXPECT_EQ(d.exit_code, 1) << d.err;
  EXPECT_NE(d.err.find("symlink to a missing file"), std::string::npos) << d.err;
  EXPECT_FALSE(fs::exists(t.file("store/none.vtu")));
}

TEST_F(OutputSafety, A254CharacterOutputNameWorks) {
  TempDir t;
  const std::string mesh = std::string(250, 'm') + ".vtu";
  const std::string image = std::string(247, 'i') + ".nii.gz";
  const std::string json = std::string(249, 'j') + ".json";
  ASSERT_EQ(mesh.size(), 254u);
  ASSERT_EQ(image.size(), 254u);
  auto p = run_voxmesh({"phantom", "sphere4", "-o", t.file(image), "--voxel", "8"});
  ASSERT_EQ(p.exit_code, 0) << p.err;
  auto r = run_voxmesh({"mesh", t.file(image), "-o", t.file(mesh), "--json", t.file(json)});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  auto c = run_voxmesh({"check", t.file(mesh), "--image", t.file(image)});
  EXPECT_EQ(c.exit_code, 0) << c.out << c.err;
  EXPECT_EQ(t.listing(), (std::vector<std::string>{image, json, mesh}));
}

// The CLI started with the documented test hook (VOXMESH_TEST_STOP_BEFORE_COMMIT): it
// stops itself with every temporary written; the test then sends `sig`, continues it, and
// expects death by that signal and nothing left but the inputs.
struct SignalCase {
  const char* name;
  int sig;
  std::vector<std::string> args;  // "@X": the test directory's X
};

class InterruptedWrite : public OutputSafety, public ::testing::WithParamInterface<SignalCase> {};

TEST_P(InterruptedWrite, LeavesNothingBehindAndDiesOfTheSignal) {
  const SignalCase& c = GetParam();
  TempDir t;
  copy_in(t, {"ph.v"});
  std::vector<std::string> argv = expand(t, c.args);
  argv.insert(argv.begin(), VOXMESH_CLI);
  std::vector<char*> args;
  for (auto& a : argv) args.push_back(a.data());
  args.push_back(nullptr);
  std::vector<std::string> env_strings = {"VOXMESH_TEST_STOP_BEFORE_COMMIT=1"};
  for (char** e = environ; *e; ++e) env_strings.push_back(*e);
  std::vector<char*> env;
  for (auto& e : env_strings) env.push_back(e.data());
  env.push_back(nullptr);
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, STDOUT_FILENO, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, "/dev/null", O_WRONLY, 0);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, args[0], &actions, nullptr, args.data(), env.data()), 0);
  posix_spawn_file_actions_destroy(&actions);
  int status = 0;
  ASSERT_EQ(::waitpid(pid, &status, WUNTRACED), pid);
  ASSERT_TRUE(WIFSTOPPED(status)) << "exited before the write phase: " << status;
  // In the write phase: a temporary is there beside the input.
  const auto during = t.listing();
  EXPECT_GT(during.size(), 1u);
  ::kill(pid, c.sig);
  ::kill(pid, SIGCONT);
  ASSERT_EQ(::waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFSIGNALED(status)) << "status " << status;
  EXPECT_EQ(WTERMSIG(status), c.sig);
  EXPECT_EQ(t.listing(), std::vector<std::string>{"ph.v"});
}

INSTANTIATE_TEST_SUITE_P(
    Writers, InterruptedWrite,
    ::testing::Values(SignalCase{"MeshVtuTerm", SIGTERM, {"mesh", "@ph.v", "-o", "@m.vtu"}},
                      SignalCase{"MeshMshInt", SIGINT, {"mesh", "@ph.v", "-o", "@m.msh"}},
                      SignalCase{"MeshVistaHup", SIGHUP, {"mesh", "@ph.v", "-o", "@m.v"}},
                      SignalCase{"PhantomAnalyzePairTerm",
                                 SIGTERM,
                                 {"phantom", "sphere4", "-o", "@p.hdr", "--voxel", "8"}},
                      SignalCase{"PhantomNrrdDetachedInt",
                                 SIGINT,
                                 {"phantom", "sphere4", "-o", "@p.nhdr", "--voxel", "8"}},
                      SignalCase{"InfoJsonHup", SIGHUP, {"info", "@ph.v", "--json", "@i.json"}}),
    [](const ::testing::TestParamInfo<SignalCase>& info) { return std::string(info.param.name); });

TEST(CliConventions, VersionNamesProjectAndLibraries) {
  auto r = run_voxmesh({"--version"});
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_EQ(r.out.rfind("voxmesh 0.", 0), 0u) << r.out;
  EXPECT_NE(r.out.find("ITK 5."), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("VTK 9."), std::string::npos) << r.out;
}

TEST(CliConventions, UnknownSubcommandIsNamedWithTheKnownOnes) {
  for (const auto& args : std::vector<std::vector<std::string>>{
           {"mseh", "x.nii"}, {"--threads", "2", "frobnicate"}, {"-q", "Mesh", "-o", "x.vtu"}}) {
    auto r = run_voxmesh(args);
    EXPECT_EQ(r.exit_code, 2) << r.err;
    EXPECT_EQ(count_lines(r.err), 1) << r.err;
    const std::string word = args[0][0] == '-' ? args[args[0] == "-q" ? 1 : 2] : args[0];
    EXPECT_NE(r.err.find("unknown subcommand '" + word + "'"), std::string::npos) << r.err;
    EXPECT_NE(r.err.find("info, mesh, phantom, check, quality, surface"), std::string::npos)
        << r.err;
  }
}

TEST_F(OutputSafety, GlobalOptionsAreAcceptedAfterTheSubcommand) {
  TempDir t;
  auto m =
      run_voxmesh({"mesh", shared("ph.v"), "-o", t.file("m.vtu"), "--quiet", "--threads", "1"});
  EXPECT_EQ(m.exit_code, 0) << m.err;
  auto i = run_voxmesh({"info", shared("ph.v"), "-q"});
  EXPECT_EQ(i.exit_code, 0) << i.err;
  auto c = run_voxmesh({"check", t.file("m.vtu"), "--threads=2"});
  EXPECT_EQ(c.exit_code, 0) << c.err;
  // Still validated where they land.
  auto bad = run_voxmesh({"mesh", shared("ph.v"), "-o", t.file("n.vtu"), "--threads", "5000"});
  EXPECT_EQ(bad.exit_code, 2) << bad.err;
  EXPECT_FALSE(fs::exists(t.file("n.vtu")));
}

TEST(CliConventions, EverySubcommandHelpEndsWithAnExampleAndTheExitCodes) {
  for (const std::string sub : {"info", "mesh", "phantom", "check", "surface"}) {
    auto r = run_voxmesh({sub, "--help"});
    EXPECT_EQ(r.exit_code, 0) << sub;
    const std::size_t example = r.out.find("Example:\n  voxmesh " + sub + " ");
    const std::size_t codes = r.out.find("Exit codes:");
    EXPECT_NE(example, std::string::npos) << r.out;
    ASSERT_NE(codes, std::string::npos) << r.out;
    EXPECT_LT(example, codes);
    for (const char* line :
         {"0  ok", "1  failure", "2  usage", "3  invalid input", "4  done, but"}) {
      EXPECT_NE(r.out.find(line, codes), std::string::npos) << sub << ": " << line;
    }
  }
  auto top = run_voxmesh({"--help"});
  EXPECT_NE(top.out.find("Exit codes:"), std::string::npos);
}

TEST_F(OutputSafety, OptionsThatDoNothingForTheOutputAreWarnedAbout) {
  TempDir t;
  struct Case {
    std::vector<std::string> args;
    std::vector<std::string> warnings;  // expected substrings, one warning line each
  };
  const std::string v = shared("ph.v");
  const std::vector<Case> cases = {
      {{"mesh", v, "-o", t.file("a.inp"), "--ascii"}, {"--ascii does nothing for '.inp'"}},
      {{"mesh", v, "-o", t.file("a.vtu"), "--msh-version", "4.1"},
       {"--msh-version does nothing for '.vtu'"}},
      {{"mesh", v, "-o", t.file("a.msh"), "--vista-hex-offset"},
       {"--vista-hex-offset does nothing for '.msh'"}},
      {{"mesh", v, "-o", t.file("a.mesh"), "--ascii", "--vista-hex-offset", "--msh-version", "2.2"},
       {"--ascii", "--msh-version", "--vista-hex-offset"}},
      {{"surface", shared("ph.vtu"), "-o", t.file("s.stl"), "--ascii"},
       {"--ascii does nothing for '.stl'"}},
      {{"check", shared("ph.vtu"), "--centroids"}, {"--centroids does nothing without --image"}},
      // Options that apply: no warning.
      {{"mesh", v, "-o", t.file("b.msh"), "--ascii", "--msh-version", "4.1"}, {}},
      {{"mesh", v, "-o", t.file("b.v"), "--vista-hex-offset"}, {}},
      {{"mesh", v, "-o", t.file("b.vtk"), "--ascii"}, {}},
  };
  for (const auto& c : cases) {
    auto r = run_voxmesh(c.args);
    EXPECT_EQ(r.exit_code, 0) << r.err;
    EXPECT_EQ(count_lines(r.err), static_cast<int>(c.warnings.size())) << r.err;
    for (const auto& w : c.warnings) {
      EXPECT_NE(r.err.find("voxmesh: warning: " + w), std::string::npos) << r.err;
    }
  }
}

// The metric columns of a hex-only or tet-only mesh: "-" (text) and null (JSON) for the
// one that does not apply, never a made-up 1.000 or 0.00.
TEST_F(OutputSafety, MetricsThatDoNotApplyAreDashesAndNulls) {
  TempDir t;
  auto tet = run_voxmesh({"mesh", shared("ph.v"), "-o", t.file("t.vtu"), "--element", "tet5",
                          "--json", t.file("t.json")});
  auto hex =
      run_voxmesh({"mesh", shared("ph.v"), "-o", t.file("h.vtu"), "--json", t.file("h.json")});
  ASSERT_EQ(tet.exit_code, 0) << tet.err;
  ASSERT_EQ(hex.exit_code, 0) << hex.err;
  auto row_of = [](const std::string& out, const std::string& label) {
    std::istringstream in(out);
    std::string line;
    while (std::getline(in, line)) {
      std::istringstream words(line);
      std::string first;
      words >> first;
      if (first == label && line.find("tets") == std::string::npos) {
        std::vector<std::string> cells{first};
        for (std::string w; words >> w;) cells.push_back(w);
        return cells;
      }
    }
    return std::vector<std::string>{};
  };
  // label tets hexes volume minvol maxvol mindih maxdih sjcorner sjgauss
  for (const std::string label : {"1", "all"}) {
    const auto trow = row_of(tet.out, label);
    ASSERT_EQ(trow.size(), 10u) << tet.out;
    EXPECT_EQ(trow[6], "54.74");
    EXPECT_EQ(trow[8], "-");
    EXPECT_EQ(trow[9], "-");
    const auto hrow = row_of(hex.out, label);
    ASSERT_EQ(hrow.size(), 10u) << hex.out;
    EXPECT_EQ(hrow[6], "-");
    EXPECT_EQ(hrow[7], "-");
    EXPECT_EQ(hrow[8], "1.000");
  }
  const auto tj = nlohmann::json::parse(read_file(t.file("t.json")));
  const auto hj = nlohmann::json::parse(read_file(t.file("h.json")));
  EXPECT_TRUE(tj["quality"]["total"]["min_scaled_jacobian_corner"].is_null());
  EXPECT_TRUE(tj["labels"][0]["min_scaled_jacobian_gauss"].is_null());
  EXPECT_NEAR(tj["quality"]["total"]["min_dihedral_deg"].get<double>(), 54.7356, 1e-3);
  EXPECT_TRUE(hj["quality"]["total"]["min_dihedral_deg"].is_null());
  EXPECT_TRUE(hj["labels"][0]["max_dihedral_deg"].is_null());
  EXPECT_NEAR(hj["quality"]["total"]["min_scaled_jacobian_corner"].get<double>(), 1.0, 1e-9);
  // check prints the same table.
  auto c = run_voxmesh({"check", t.file("t.vtu")});
  EXPECT_EQ(row_of(c.out, "all")[8], "-");
}

TEST_F(OutputSafety, BytesPerElementOnlyForMeshesWhereItMeansSomething) {
  TempDir t;
  // 8 mm: 6 403 hexahedra, below the 10 000 threshold.
  auto small = run_voxmesh({"mesh", shared("ph.v"), "-o", t.file("s.vtu")});
  ASSERT_EQ(small.exit_code, 0) << small.err;
  EXPECT_NE(small.out.find("peak memory"), std::string::npos);
  EXPECT_EQ(small.out.find("bytes per element"), std::string::npos) << small.out;
  // 8 mm tet5: 5 x 6 403 = 32 015 tetrahedra, above it.
  auto large = run_voxmesh({"mesh", shared("ph.v"), "-o", t.file("l.vtu"), "--element", "tet5"});
  ASSERT_EQ(large.exit_code, 0) << large.err;
  EXPECT_NE(large.out.find("bytes per element)"), std::string::npos) << large.out;
}

}  // namespace
}  // namespace voxmesh
