// fuzz_image_readers: the image reader fuzzer (image_fuzz.h) from the command line, for
// runs longer than the test suite's (README, "Tests", "Fuzzing").
//   fuzz_image_readers [--inputs N] [--seconds S] [--seed X] [--timeout S]
//                      [--findings DIR] [--replay DIR]
// Exit status 0 when no input gave a finding, 1 when one did, 2 on a usage error.

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <string>

#include "fuzz_support/image_fuzz.h"

namespace {

void print_findings(const std::vector<voxmesh::fuzz::Finding>& findings) {
  for (const auto& f : findings) {
    std::printf("finding: input %lld (%s) %s: %s%s%s\n", static_cast<long long>(f.index),
                f.family.c_str(), f.kind.c_str(), f.detail.c_str(), f.saved.empty() ? "" : " -> ",
                f.saved.c_str());
  }
}

}  // namespace

int main(int argc, char** argv) {
  voxmesh::fuzz::FuzzOptions options;
  options.max_inputs = 1000000;
  options.progress = true;
  std::string replay;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) {
      std::fprintf(stderr, "fuzz_image_readers: %s needs a value\n", a.c_str());
      return 2;
    }
    const char* v = argv[++i];
    if (a == "--inputs") {
      options.max_inputs = std::atoll(v);
    } else if (a == "--seconds") {
      options.max_seconds = std::atof(v);
    } else if (a == "--seed") {
      options.seed = std::strtoull(v, nullptr, 10);
    } else if (a == "--timeout") {
      options.timeout_seconds = std::atoi(v);
    } else if (a == "--findings") {
      options.findings_dir = v;
    } else if (a == "--replay") {
      replay = v;
    } else {
      std::fprintf(stderr, "fuzz_image_readers: unknown option %s\n", a.c_str());
      return 2;
    }
  }
  if (!replay.empty()) {
    std::vector<std::string> files;
    const auto findings = voxmesh::fuzz::replay_directory(replay, options.timeout_seconds, &files);
    std::printf("replayed %zu files, %zu findings\n", files.size(), findings.size());
    print_findings(findings);
    return findings.empty() ? 0 : 1;
  }
  const voxmesh::fuzz::FuzzSummary s = voxmesh::fuzz::run_fuzz(options);
  std::printf("%s\n", s.brief().c_str());
  for (const auto& [family, n] : s.inputs_per_family) {
    std::printf("  %-26s %lld inputs\n", family.c_str(), static_cast<long long>(n));
  }
  print_findings(s.findings);
  return s.findings.empty() ? 0 : 1;
}
