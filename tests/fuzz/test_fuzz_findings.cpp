// One test per fuzzer finding that was fixed in voxmesh: the stored input
// (tests/data/fuzz/regressions/<name>/, described in its FINDING.txt) now gives the
// error a user can act on. The crash-free replay of all of them under the time limit
// (and, under ASan, the leak check) is ImageFuzz.RegressionInputsGiveAnImageOrAStatus.

#include <gtest/gtest.h>

#include <ostream>
#include <string>

#include "voxmesh/io/image_io.h"

namespace voxmesh::io {
namespace {

std::string regression(const std::string& name, const std::string& file) {
  return std::string(VOXMESH_TEST_DATA) + "/fuzz/regressions/" + name + "/" + file;
}

struct Expected {
  const char* name;
  const char* file;
  ErrorCode code;
  const char* message;  // a substring of the one-line message
};

// The name, not the bytes, in test listings.
void PrintTo(const Expected& e, std::ostream* os) { *os << e.name; }

class FuzzFinding : public ::testing::TestWithParam<Expected> {};

TEST_P(FuzzFinding, GivesItsError) {
  const Expected& e = GetParam();
  auto image = read_label_image(regression(e.name, e.file));
  ASSERT_FALSE(image) << e.name << " was read as an image";
  EXPECT_EQ(image.status().code(), e.code) << image.status().message();
  EXPECT_NE(image.status().message().find(e.message), std::string::npos)
      << image.status().message();
  for (char c : image.status().message()) {
    EXPECT_GE(static_cast<unsigned char>(c), 0x20) << "control character in the message";
  }
}

const Expected kFindings[] = {
    // An ElementType MetaIO does not know: ITK's GetComponentSize threw out of the reader.
    {"meta-unknown-element-type-mhd", "s.mhd", ErrorCode::kUnsupportedFormat, "voxel type"},
    {"meta-unknown-element-type-mha", "s.mha", ErrorCode::kUnsupportedFormat, "voxel type"},
    // NDims huge, negative or beyond 64 bits: MetaIO looped for minutes.
    {"meta-ndims-overflow", "s.mha", ErrorCode::kCorruptFile, "NDims"},
    {"meta-ndims-negative", "s.mhd", ErrorCode::kCorruptFile, "NDims"},
    {"meta-ndims-huge", "s.mha", ErrorCode::kCorruptFile, "NDims"},
    // Slice file patterns with step 0 (SIGFPE) or a non-integer step (heap overflow).
    {"meta-pattern-step-zero", "s.mha", ErrorCode::kCorruptFile, "ElementDataFile"},
    {"meta-pattern-step-inf", "s.mhd", ErrorCode::kCorruptFile, "ElementDataFile"},
    // Objects of unknown type: NULL dereference inside libvistaio.
    {"vista-unknown-type", "s.v", ErrorCode::kCorruptFile, "unknown Vista type"},
    {"vista-unknown-type-percent", "s.v", ErrorCode::kCorruptFile, "unknown Vista type"},
    {"vista-quote-in-type-name", "s.v", ErrorCode::kCorruptFile, "unknown Vista type"},
    {"vista-quoted-type-name", "s.v", ErrorCode::kCorruptFile, "unknown Vista type"},
    {"vista-brace-in-type-name", "s.v", ErrorCode::kCorruptFile, "unknown Vista type"},
    {"vista-form-feed-in-type-name", "s.v", ErrorCode::kCorruptFile, "unknown Vista type"},
    // Control characters of the file quoted in libvistaio's message.
    {"vista-control-chars-in-message", "s.v", ErrorCode::kCorruptFile, "attribute"},
    // Over-long NRRD header lines: stack smashing in teem's error formatting.
    {"nrrd-long-line-detached", "s.nhdr", ErrorCode::kCorruptFile, "bytes long"},
    {"nrrd-long-line-attached", "s.nrrd", ErrorCode::kCorruptFile, "bytes long"},
    // Slice file patterns over a huge range: teem formats every name (hang).
    {"nrrd-pattern-range-huge", "s.nhdr", ErrorCode::kCorruptFile, "does not number"},
    {"nrrd-pattern-range-int-max", "s.nhdr", ErrorCode::kCorruptFile, "does not number"},
    // Sizes far beyond the data: an 8 GiB buffer was allocated before teem noticed.
    {"nrrd-huge-sizes-gzip", "s.nrrd", ErrorCode::kCorruptFile, "voxel data needs"},
    {"nrrd-huge-sizes-raw", "s.nrrd", ErrorCode::kCorruptFile, "voxel data needs"},
    // Control characters of the file quoted in our own messages.
    {"vista-cr-in-voxel-message", "s.v", ErrorCode::kCorruptFile, "voxel attribute"},
    {"meta-cr-in-ndims-message", "s.mha", ErrorCode::kCorruptFile, "NDims"},
    // A long garbage value in text data: stack smashing in teem's error formatting.
    {"nrrd-ascii-garbage-value", "s.nrrd", ErrorCode::kCorruptFile, "64 characters"},
    // Text voxels of a string type: heap overflow inside MetaIO.
    {"meta-string-element-type", "s.mhd", ErrorCode::kUnsupportedFormat, "MET_STRING"},
    // CompressedDataSize negative or beyond the file: MetaIO allocated it unchecked.
    {"meta-compressed-size-negative", "s.mha", ErrorCode::kCorruptFile, "CompressedDataSize"},
    {"meta-compressed-size-huge", "s.mha", ErrorCode::kCorruptFile, "CompressedDataSize"},
    {"meta-compressed-size-beyond-file", "s.mha", ErrorCode::kCorruptFile, "truncated"},
    // Block length or offset near INT64_MAX: signed overflow in our block check.
    {"vista-length-overflow", "s.v", ErrorCode::kCorruptFile, "truncated"},
    {"vista-data-offset-overflow", "s.v", ErrorCode::kCorruptFile, "truncated"},
    // A type name ending in ':' ("image: imag: {") or empty ("image:\t{"): libvistaio's
    // VistaIOLookupType crashed on it (SIGSEGV in strcmp).
    {"vista-type-name-ends-in-colon", "s.v", ErrorCode::kCorruptFile, "unknown Vista type"},
    {"vista-type-name-ends-in-colon-oblique", "s.v", ErrorCode::kCorruptFile, "unknown Vista type"},
    {"vista-empty-type-name-after-tab", "s.v", ErrorCode::kCorruptFile, "unknown Vista type"},
    // A 0xff byte inside a type name: the first scan ended the word there, libvistaio did not.
    {"vista-high-byte-in-type-name", "s.v", ErrorCode::kCorruptFile, "unknown Vista type"},
    // A 348-byte NIfTI-1 header with magic "n+2", swapped by dim[0]: nifticlib swapped
    // it as a NIfTI-2 header, past its stack copy (stack smashing).
    {"nifti1-header-nifti2-magic-stack-smash", "s.nii", ErrorCode::kCorruptFile, "field magic"},
    // Text data in a device ("data file: /dev/zero"): teem's fscanf ran off the stack.
    {"nrrd-ascii-data-file-dev-zero", "s.nrrd", ErrorCode::kCorruptFile, "not a regular file"},
    {"nrrd-ascii-data-file-dev-zero-first-line", "s.nrrd", ErrorCode::kCorruptFile,
     "not a regular file"},
    // A long garbage value in detached text data: as nrrd-ascii-garbage-value.
    {"nrrd-ascii-detached-garbage-value", "s.nhdr", ErrorCode::kCorruptFile, "64 characters"},
    // gzip data in /dev/zero: teem inflated forever (hang).
    {"nrrd-gzip-data-file-dev-zero-hang", "s.nrrd", ErrorCode::kCorruptFile, "not a regular file"},
    // A blank or over-long line where a LIST slice name belongs: MetaIO wrote before its
    // line buffer.
    {"meta-list-blank-line", "s.mhd", ErrorCode::kCorruptFile, "empty line"},
    {"meta-list-long-name-line", "s.mhd", ErrorCode::kCorruptFile, "over 1022 characters"},
    // A control character in a missing data file's name, quoted in our message.
    {"meta-control-char-in-data-file-name", "s.mhd", ErrorCode::kCorruptFile, "is missing"},
    {"meta-cr-in-local-message", "s.mha", ErrorCode::kCorruptFile, "is missing"},
    // A data file name too long for the file system: fs::exists threw out of the reader.
    {"meta-data-file-name-too-long", "s.mhd", ErrorCode::kCorruptFile, "is missing"},
    {"meta-local-suffix-name-too-long", "s.mha", ErrorCode::kCorruptFile, "is missing"},
    // A CR in a NRRD data file pattern, quoted in our message.
    {"nrrd-pattern-cr-in-message", "s.nhdr", ErrorCode::kCorruptFile, "does not number"},
};

INSTANTIATE_TEST_SUITE_P(Regressions, FuzzFinding, ::testing::ValuesIn(kFindings),
                         [](const ::testing::TestParamInfo<Expected>& info) {
                           std::string n = info.param.name;
                           for (char& c : n)
                             if (c == '-') c = '_';
                           return n;
                         });

}  // namespace
}  // namespace voxmesh::io
