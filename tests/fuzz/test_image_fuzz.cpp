// The image reader fuzzer (fuzz_support/image_fuzz.h): its seeds are valid, its inputs
// reproducible, a smoke run and the stored regression inputs give only images and clean
// statuses. The long run (label `long`) is the same loop over many more inputs.

#include <gtest/gtest.h>

#include <cstdlib>
#include <set>
#include <string>
#include <vector>

#include "fuzz_support/image_fuzz.h"
#include "util/process.h"

namespace voxmesh::fuzz {
namespace {

std::string describe(const std::vector<Finding>& findings) {
  std::string out;
  for (const auto& f : findings) {
    out += "  input " + std::to_string(f.index) + " (" + f.family + ") " + f.kind + ": " +
           f.detail + "\n";
  }
  return out;
}

TEST(ImageFuzz, EverySeedReadsBackAsAnImageAndEveryFormatIsSeeded) {
  const std::vector<FuzzCase> seeds = make_seed_cases();
  std::set<std::string> extensions;
  for (const FuzzCase& c : seeds) {
    testutil::TempDir dir;
    for (const auto& [name, bytes] : c.files) {
      std::FILE* f = std::fopen(dir.file(name).c_str(), "wb");
      ASSERT_NE(f, nullptr);
      std::fwrite(bytes.data(), 1, bytes.size(), f);
      std::fclose(f);
    }
    const ReadVerdict v = read_case_files(dir.path(), c.main);
    EXPECT_EQ(v.outcome, Outcome::kImage) << c.family << ": " << v.detail;
    extensions.insert(c.main.substr(c.main.find('.')));
  }
  EXPECT_EQ(extensions, (std::set<std::string>{".nii", ".nii.gz", ".hdr", ".nrrd", ".nhdr", ".mha",
                                               ".mhd", ".v"}));
  EXPECT_GE(seeds.size(), 30u);
}

TEST(ImageFuzz, InputsAreAFunctionOfSeedAndIndex) {
  const std::vector<FuzzCase> seeds = make_seed_cases();
  int differ = 0;
  for (std::int64_t i = 0; i < 200; ++i) {
    const FuzzCase a = make_input(seeds, 7, i);
    const FuzzCase b = make_input(seeds, 7, i);
    EXPECT_EQ(a.family, b.family);
    EXPECT_EQ(a.files, b.files) << "input " << i;
    const FuzzCase other = make_input(seeds, 8, i);
    if (other.files != a.files) ++differ;
  }
  EXPECT_GT(differ, 150);
}

// Findings fail the run. (The NIfTI findings of the first runs, aborts inside VNL on a
// non-finite sform or quaternion, and hangs, were fixed by the nifticlib reader with its
// header validation; their inputs are regressions/nifti-*.)
const std::vector<Finding>& failing(const FuzzSummary& s) { return s.findings; }

// A few thousand inputs over every seed: each gives an image or a one-line Status.
TEST(ImageFuzz, SmokeRunGivesOnlyImagesAndStatuses) {
  FuzzOptions options;
  options.seed = 1;
  options.max_inputs = 2000;
  options.timeout_seconds = 60;
  const FuzzSummary s = run_fuzz(options);
  std::printf("%s\n", s.brief().c_str());
  EXPECT_EQ(s.inputs, options.max_inputs);
  EXPECT_EQ(s.images + s.statuses + static_cast<std::int64_t>(s.findings.size()), s.inputs);
  EXPECT_GT(s.images, 0);
  EXPECT_GT(s.statuses, 0);
  EXPECT_EQ(s.inputs_per_family.size(), s.seed_cases);  // every seed was mutated
  const std::vector<Finding> bad = failing(s);
  EXPECT_TRUE(bad.empty()) << describe(bad);
}

// Inputs that once crashed, hung or misbehaved (tests/data/fuzz/regressions/, each with
// its FINDING.txt): each now gives an image or a clean Status, without leaks under ASan.
TEST(ImageFuzz, RegressionInputsGiveAnImageOrAStatus) {
  std::vector<std::string> files;
  const auto findings =
      replay_directory(std::string(VOXMESH_TEST_DATA) + "/fuzz/regressions", 60, &files);
  EXPECT_FALSE(files.empty());
  EXPECT_TRUE(findings.empty()) << describe(findings);
}

// Label `long`: VOXMESH_FUZZ_INPUTS inputs (default 100 000) with VOXMESH_FUZZ_SEED.
TEST(ImageFuzz, LongRun) {
  FuzzOptions options;
  const char* n = std::getenv("VOXMESH_FUZZ_INPUTS");
  const char* seed = std::getenv("VOXMESH_FUZZ_SEED");
  options.max_inputs = n ? std::atoll(n) : 100000;
  options.seed = seed ? std::strtoull(seed, nullptr, 10) : 2;
  options.timeout_seconds = 60;
  const FuzzSummary s = run_fuzz(options);
  std::printf("%s\n", s.brief().c_str());
  EXPECT_EQ(s.inputs, options.max_inputs);
  const std::vector<Finding> bad = failing(s);
  EXPECT_TRUE(bad.empty()) << describe(bad);
}

}  // namespace
}  // namespace voxmesh::fuzz
