// A seeded, structure-aware mutation fuzzer for the label image readers
// (io::read_label_image: NIfTI .nii/.nii.gz/.hdr+.img, NRRD .nrrd/.nhdr, MetaImage
// .mha/.mhd, Vista .v).
//
// Seeds are small valid images written by io::write_label_image plus hand-made header
// variants (other voxel types, byte orders, encodings, slice lists). Input i of a run is
// a deterministic function of (seed, i): one seed case and one to six mutations of its
// header fields (numbers replaced by 0, -1, NaN, Inf, huge values; values replaced by
// other keywords; lines deleted, duplicated, swapped, inserted), its bytes (flips,
// truncation at every length class) or its data (shorter, longer). So any input can be
// regenerated from its number alone, and a finding is saved by regenerating it.
//
// Inputs run in a forked child process that reads them one after the other (a fork
// server: one fork per crash, not per input) with alarm() as the per-input time limit.
// A finding is an input whose read crashes, aborts, hangs, trips a sanitizer (under
// VOXMESH_SANITIZE every ASan/UBSan report ends the child with kSanitizerExit), throws,
// returns a Status without a one-line message, or returns an image whose geometry or
// label count is inconsistent.
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace voxmesh::fuzz {

// One input: a set of files written side by side into one directory; `main` is the one
// read_label_image is given (the others are its companions: .img, .raw, slice files).
struct FuzzCase {
  std::string family;                        // seed name, e.g. "nhdr-raw-u8"
  std::string main;                          // file name of the header/image file
  std::map<std::string, std::string> files;  // file name -> bytes
};

// The seed corpus, built fresh by the library's own writers (plus hand-made headers).
std::vector<FuzzCase> make_seed_cases();

// Input `index` of a run with `seed`: a mutated copy of one of `seeds`.
FuzzCase make_input(const std::vector<FuzzCase>& seeds, std::uint64_t seed, std::int64_t index);

// What reading one input gave.
enum class Outcome { kImage, kStatus, kFinding };
struct ReadVerdict {
  Outcome outcome = Outcome::kStatus;
  std::string detail;  // the finding ("" otherwise)
};
// Writes `c` into `dir` (an existing directory, emptied of the previous input's files
// by the caller) and reads it in this process.
ReadVerdict read_case_files(const std::string& dir, const std::string& main_file);

struct FuzzOptions {
  std::uint64_t seed = 1;
  std::int64_t max_inputs = 1000;  // stop after this many inputs ...
  double max_seconds = 0;          // ... or after this long (0: no time limit)
  int timeout_seconds = 10;        // per input; longer is a hang
  std::string work_dir;            // scratch directory (created, removed at the end)
  std::string findings_dir;        // where findings are saved ("" : not saved)
  bool progress = false;           // a line on stderr every 10 000 inputs
};

struct Finding {
  std::int64_t index = 0;
  std::string family;
  std::string kind;    // crash, hang, sanitizer, exception, bad-status, bad-image
  std::string detail;  // signal, first sanitizer lines, message
  std::string saved;   // directory the input was saved into ("" when not saved)
};

struct FuzzSummary {
  std::int64_t inputs = 0;    // inputs read to the end (findings included)
  std::int64_t images = 0;    // inputs that gave a LabelImage
  std::int64_t statuses = 0;  // inputs that gave an error Status
  std::int64_t restarts = 0;  // child processes started
  double seconds = 0;
  std::size_t seed_cases = 0;
  std::int64_t seed_bytes = 0;
  std::vector<Finding> findings;
  std::map<std::string, std::int64_t> inputs_per_family;
  // "inputs N, images N, statuses N, findings N, S s, R inputs/s, corpus C cases (B bytes)"
  std::string brief() const;
};

// Runs inputs 0, 1, ... until max_inputs or max_seconds.
FuzzSummary run_fuzz(const FuzzOptions& options);

// Reads every image file under `dir` (recursively; companions .img/.raw/slice files are
// skipped) each in its own child with the time limit; one Finding per file that does
// not give a LabelImage or a clean Status. `files` receives the files replayed.
std::vector<Finding> replay_directory(const std::string& dir, int timeout_seconds,
                                      std::vector<std::string>* files);

// Exit code the sanitizers are told to use (see __asan_default_options in image_fuzz.cpp).
constexpr int kSanitizerExit = 77;

}  // namespace voxmesh::fuzz
