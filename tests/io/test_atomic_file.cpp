// AtomicFile and the output-path checks: what may be replaced (read-only files refused,
// symlinks written through, mode and owner kept), temporary names within NAME_MAX, and
// temporaries removed when the process is killed by SIGINT, SIGTERM or SIGHUP.
#include <gtest/gtest.h>
#include <limits.h>
#include <signal.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <string>

#include "util/process.h"
#include "voxmesh/io/atomic_file.h"
#include "voxmesh/io/output_paths.h"

namespace voxmesh::io {
namespace {

namespace fs = std::filesystem;
using testutil::TempDir;

std::string slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), {});
}

void spit(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// Writes `text` to `path` through an AtomicFile of `layout` and commits.
Status write_atomically(const std::string& path, const std::string& text,
                        AtomicFile::TempLayout layout = AtomicFile::TempLayout::kSuffix) {
  AtomicFile file(path, layout);
  VOXMESH_RETURN_IF_ERROR(file.ready());
  spit(file.temp_path(), text);
  return file.commit();
}

mode_t mode_of(const std::string& path) {
  struct stat st;
  EXPECT_EQ(::stat(path.c_str(), &st), 0) << path;
  return st.st_mode & 07777;
}

class AtomicFileLayout : public ::testing::TestWithParam<AtomicFile::TempLayout> {};

}  // namespace

// Readable test names in gtest and CTest listings.
void PrintTo(AtomicFile::TempLayout layout, std::ostream* os) {
  *os << (layout == AtomicFile::TempLayout::kSuffix ? "kSuffix" : "kDirectory");
}

namespace {

std::string layout_name(const ::testing::TestParamInfo<AtomicFile::TempLayout>& info) {
  return info.param == AtomicFile::TempLayout::kSuffix ? "Suffix" : "Directory";
}

TEST_P(AtomicFileLayout, TemporaryNamesFitNameMaxForA254CharacterName) {
  TempDir dir;
  const std::string name = std::string(250, 'a') + ".vtu";
  ASSERT_EQ(name.size(), 254u);
  const std::string path = dir.file(name);
  {
    AtomicFile file(path, GetParam());
    ASSERT_TRUE(file.ready().is_ok()) << file.ready().message();
    for (const fs::path& part : fs::path(file.temp_path())) {
      EXPECT_LE(part.string().size(), static_cast<std::size_t>(NAME_MAX)) << part;
    }
    EXPECT_LT(file.temp_path().size(), static_cast<std::size_t>(PATH_MAX));
    spit(file.temp_path(), "data");
    ASSERT_TRUE(file.commit().is_ok());
  }
  EXPECT_EQ(slurp(path), "data");
  EXPECT_EQ(dir.listing(), std::vector<std::string>{name});
}

// A final path a few bytes below PATH_MAX: the temporary is cut to fit, or, where the
// final name itself leaves no room (kDirectory keeps it inside its directory), ready()
// refuses with a message instead of a failed open later.
TEST_P(AtomicFileLayout, PathsNearPathMaxGetTemporariesThatFitOrAClearRefusal) {
  TempDir dir;
  // A directory exactly 250 bytes below PATH_MAX, in components of at most 200 bytes.
  std::string deep = dir.path();
  const std::size_t deep_size = PATH_MAX - 250;
  while (deep.size() + 201 + 20 < deep_size) deep += "/" + std::string(200, 'd');
  deep += "/" + std::string(deep_size - deep.size() - 1, 'e');
  ASSERT_EQ(deep.size(), deep_size);
  ASSERT_TRUE(fs::create_directories(deep));
  const std::string name = std::string(184, 'n') + ".vtu";
  const std::string path = deep + "/" + name;  // 60 bytes below PATH_MAX
  ASSERT_EQ(path.size(), static_cast<std::size_t>(PATH_MAX - 61));
  {
    AtomicFile file(path, GetParam());
    ASSERT_TRUE(file.ready().is_ok()) << file.ready().message();
    EXPECT_LT(file.temp_path().size(), static_cast<std::size_t>(PATH_MAX));
    spit(file.temp_path(), "deep");
    ASSERT_TRUE(file.commit().is_ok());
    EXPECT_EQ(slurp(path), "deep");
  }
  // The final name so long that "<dir>/<temp dir>/<name>" cannot fit.
  const std::string longest(240, 'x');  // 9 bytes below PATH_MAX
  AtomicFile file(deep + "/" + longest, GetParam());
  if (GetParam() == AtomicFile::TempLayout::kDirectory) {
    ASSERT_FALSE(file.ready().is_ok());
    EXPECT_NE(file.ready().message().find("PATH_MAX"), std::string::npos);
    EXPECT_FALSE(file.commit().is_ok());
  } else {
    ASSERT_TRUE(file.ready().is_ok()) << file.ready().message();
    EXPECT_LT(file.temp_path().size(), static_cast<std::size_t>(PATH_MAX));
    spit(file.temp_path(), "x");
    EXPECT_TRUE(file.commit().is_ok());
    EXPECT_EQ(slurp(deep + "/" + longest), "x");
  }
}

TEST_P(AtomicFileLayout, LongNamesSharingAPrefixGetDistinctTemporaries) {
  TempDir dir;
  const std::string prefix(253, 'b');
  AtomicFile a(dir.file(prefix + "1.v"), GetParam());
  AtomicFile b(dir.file(prefix + "2.v"), GetParam());
  EXPECT_NE(a.temp_path(), b.temp_path());
  // And the cut names differ by more than the counter: the hash of the full name.
  const std::string ta = fs::path(a.temp_path()).filename().string();
  const std::string tb = fs::path(b.temp_path()).filename().string();
  EXPECT_NE(ta.substr(0, ta.find(".tmp")), tb.substr(0, tb.find(".tmp")));
}

TEST_P(AtomicFileLayout, ReadOnlyFilesAreRefusedAndKept) {
  for (mode_t mode : {0444, 0400, 0555}) {
    TempDir dir;
    const std::string path = dir.file("out.vtu");
    spit(path, "precious");
    ASSERT_EQ(::chmod(path.c_str(), mode), 0);
    const Status s = write_atomically(path, "new", GetParam());
    ASSERT_FALSE(s.is_ok()) << std::oct << mode;
    EXPECT_EQ(s.code(), ErrorCode::kIoError);
    EXPECT_NE(s.message().find("read-only"), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(path), std::string::npos) << s.message();
    EXPECT_EQ(slurp(path), "precious");
    EXPECT_EQ(mode_of(path), mode);
    EXPECT_EQ(dir.listing(), std::vector<std::string>{"out.vtu"});  // no temporary left
  }
}

TEST_P(AtomicFileLayout, DirectoriesAndDanglingSymlinksAreRefused) {
  TempDir dir;
  fs::create_directory(dir.file("d.vtu"));
  fs::create_symlink("missing.vtu", dir.file("l.vtu"));
  const Status d = write_atomically(dir.file("d.vtu"), "x", GetParam());
  EXPECT_NE(d.message().find("directory"), std::string::npos) << d.message();
  const Status l = write_atomically(dir.file("l.vtu"), "x", GetParam());
  EXPECT_NE(l.message().find("symlink to a missing file"), std::string::npos) << l.message();
  EXPECT_FALSE(fs::exists(dir.file("missing.vtu")));
  EXPECT_EQ(dir.listing(), (std::vector<std::string>{"d.vtu", "l.vtu"}));
}

TEST_P(AtomicFileLayout, ReplacedFilesKeepTheirMode) {
  for (mode_t mode : {0600, 0640, 0755, 0664}) {
    TempDir dir;
    const std::string path = dir.file("out.msh");
    spit(path, "old");
    ASSERT_EQ(::chmod(path.c_str(), mode), 0);
    ASSERT_TRUE(write_atomically(path, "new", GetParam()).is_ok());
    EXPECT_EQ(slurp(path), "new");
    EXPECT_EQ(mode_of(path), mode) << std::oct << mode;
  }
}

TEST_P(AtomicFileLayout, ReplacedFilesKeepTheirOwnerWhenPermitted) {
  if (::geteuid() != 0) GTEST_SKIP() << "changing the owner needs root";
  TempDir dir;
  const std::string path = dir.file("out.inp");
  spit(path, "old");
  ASSERT_EQ(::chown(path.c_str(), 1234, 5678), 0);
  ASSERT_EQ(::chmod(path.c_str(), 0640), 0);
  ASSERT_TRUE(write_atomically(path, "new", GetParam()).is_ok());
  struct stat st;
  ASSERT_EQ(::stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_uid, 1234u);
  EXPECT_EQ(st.st_gid, 5678u);
  EXPECT_EQ(st.st_mode & 07777, 0640u);
}

TEST_P(AtomicFileLayout, SymlinksAreWrittenThrough) {
  TempDir dir;
  fs::create_directory(dir.file("real"));
  const std::string target = dir.file("real/target.vtu");
  spit(target, "old");
  ASSERT_EQ(::chmod(target.c_str(), 0600), 0);
  fs::create_symlink("real/target.vtu", dir.file("link.vtu"));      // relative
  fs::create_symlink(dir.file("link.vtu"), dir.file("link2.vtu"));  // a chain, absolute
  for (const char* link : {"link.vtu", "link2.vtu"}) {
    const std::string text = std::string("through ") + link;
    AtomicFile file(dir.file(link), GetParam());
    EXPECT_EQ(file.final_path(), fs::canonical(target).string());
    spit(file.temp_path(), text);
    ASSERT_TRUE(file.commit().is_ok());
    EXPECT_TRUE(fs::is_symlink(dir.file("link.vtu")));
    EXPECT_TRUE(fs::is_symlink(dir.file("link2.vtu")));
    EXPECT_EQ(slurp(target), text);
    EXPECT_EQ(mode_of(target), 0600u);
  }
  EXPECT_EQ(dir.listing(), (std::vector<std::string>{"link.vtu", "link2.vtu", "real"}));
  EXPECT_EQ(fs::directory_iterator(dir.file("real"))->path().filename(), "target.vtu");
}

TEST_P(AtomicFileLayout, ASymlinkToAReadOnlyFileIsRefused) {
  TempDir dir;
  spit(dir.file("t.v"), "precious");
  ASSERT_EQ(::chmod(dir.file("t.v").c_str(), 0444), 0);
  fs::create_symlink("t.v", dir.file("l.v"));
  EXPECT_FALSE(write_atomically(dir.file("l.v"), "new", GetParam()).is_ok());
  EXPECT_EQ(slurp(dir.file("t.v")), "precious");
}

// A child process writes through AtomicFiles of both layouts (one with a companion
// file), then is killed by `sig` before committing: it must die of that signal (the
// default action is re-raised) and leave nothing behind.
class AtomicFileSignal : public ::testing::TestWithParam<int> {};

TEST_P(AtomicFileSignal, TemporariesAreRemovedAndTheProcessDiesOfTheSignal) {
  TempDir dir;
  const int sig = GetParam();
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    AtomicFile file(dir.file("mesh.vtu"));
    AtomicFile pair(dir.file("image.hdr"), AtomicFile::TempLayout::kDirectory);
    spit(file.temp_path(), "partial");
    spit(pair.temp_path(), "header");
    spit((fs::path(pair.temp_path()).parent_path() / "image.img").string(), "voxels");
    ::raise(sig);
    ::_exit(99);  // not reached when the signal kills us
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFSIGNALED(status)) << "exit status " << status;
  EXPECT_EQ(WTERMSIG(status), sig);
  EXPECT_TRUE(dir.listing().empty()) << dir.listing().front();
}

INSTANTIATE_TEST_SUITE_P(Signals, AtomicFileSignal, ::testing::Values(SIGINT, SIGTERM, SIGHUP),
                         [](const ::testing::TestParamInfo<int>& info) {
                           return std::string(info.param == SIGINT    ? "SIGINT"
                                              : info.param == SIGTERM ? "SIGTERM"
                                                                      : "SIGHUP");
                         });

// A host program's own handler (or SIG_IGN) is left alone.
TEST(AtomicFileSignalPolicy, AnIgnoredSignalStaysIgnored) {
  TempDir dir;
  const pid_t child = ::fork();
  ASSERT_GE(child, 0);
  if (child == 0) {
    // A fresh process image would be needed to test "first use" exactly; here the
    // parent may have installed the handlers already, so set SIG_IGN and check that a
    // new AtomicFile does not take it back.
    ::signal(SIGHUP, SIG_IGN);
    AtomicFile file(dir.file("out.vtu"));
    spit(file.temp_path(), "x");
    ::raise(SIGHUP);
    ::_exit(file.commit().is_ok() ? 0 : 1);
  }
  int status = 0;
  ASSERT_EQ(::waitpid(child, &status, 0), child);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_EQ(WEXITSTATUS(status), 0);
  EXPECT_EQ(slurp(dir.file("out.vtu")), "x");
}

INSTANTIATE_TEST_SUITE_P(Layouts, AtomicFileLayout,
                         ::testing::Values(AtomicFile::TempLayout::kSuffix,
                                           AtomicFile::TempLayout::kDirectory),
                         layout_name);

TEST(OutputPaths, InputFilesNameTheCompanionsHeadersPointTo) {
  TempDir dir;
  spit(dir.file("a.mhd"), "NDims = 3\nElementDataFile = data/a.raw\n");
  spit(dir.file("b.nhdr"), "NRRD0004\ntype: short\ndata file: b.raw.gz\n");
  spit(dir.file("c.mhd"), "ElementDataFile = LOCAL\n");
  const auto a = input_files(dir.file("a.mhd"));
  EXPECT_EQ(a, (std::vector<std::string>{dir.file("a.mhd"), dir.file("data/a.raw")}));
  const auto b = input_files(dir.file("b.nhdr"));
  EXPECT_EQ(b, (std::vector<std::string>{dir.file("b.nhdr"), dir.file("b.raw.gz")}));
  EXPECT_EQ(input_files(dir.file("c.mhd")).size(), 1u);
  const auto h = input_files(dir.file("x.hdr"));
  EXPECT_NE(std::find(h.begin(), h.end(), dir.file("x.img")), h.end());
  const auto i = input_files(dir.file("x.img"));
  EXPECT_NE(std::find(i.begin(), i.end(), dir.file("x.hdr")), i.end());
}

TEST(OutputPaths, SameFileIsSeenThroughLinksAndSpellings) {
  TempDir dir;
  const std::string input = dir.file("ph.v");
  spit(input, "image");
  fs::create_symlink("ph.v", dir.file("sym.v"));
  fs::create_hard_link(input, dir.file("hard.v"));
  fs::create_directory(dir.file("sub"));
  const std::vector<NamedPath> in = {{"input", input}};
  for (const std::string& out : {input, dir.file("sym.v"), dir.file("hard.v"),
                                 dir.file("sub/../ph.v"), dir.path() + "//ph.v"}) {
    const Status s = check_outputs_distinct(in, {{"-o", out}});
    ASSERT_FALSE(s.is_ok()) << out;
    EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
    EXPECT_NE(s.message().find(out), std::string::npos) << s.message();
    EXPECT_NE(s.message().find(input), std::string::npos) << s.message();
  }
  // A relative spelling from the current directory.
  const fs::path cwd = fs::current_path();
  fs::current_path(dir.path());
  EXPECT_FALSE(check_outputs_distinct({{"input", "ph.v"}}, {{"-o", "./sub/../ph.v"}}).is_ok());
  EXPECT_FALSE(check_outputs_distinct({{"input", input}}, {{"-o", "ph.v"}}).is_ok());
  fs::current_path(cwd);
  // Different files, and empty paths, are fine.
  EXPECT_TRUE(check_outputs_distinct(in, {{"-o", dir.file("m.vtu")}, {"--json", ""}}).is_ok());
}

TEST(OutputPaths, OutputsMustDifferFromEachOtherAndFromCompanions) {
  TempDir dir;
  spit(dir.file("x.hdr"), "h");
  spit(dir.file("x.img"), "i");
  const Status c =
      check_outputs_distinct({{"input", dir.file("x.hdr")}}, {{"--json", dir.file("x.img")}});
  EXPECT_NE(c.message().find("data file"), std::string::npos) << c.message();
  // Two outputs that do not exist yet, spelt differently.
  fs::create_directory(dir.file("sub"));
  const Status o =
      check_outputs_distinct({}, {{"-o", dir.file("m.vtu")}, {"--json", dir.file("sub/../m.vtu")}});
  ASSERT_FALSE(o.is_ok());
  EXPECT_NE(o.message().find("--json"), std::string::npos);
  EXPECT_NE(o.message().find("-o"), std::string::npos);
}

}  // namespace
}  // namespace voxmesh::io
