// Which image format a path names. The extension is the contract of image_io.h: a file
// named .nii.gz that is not NIfTI is reported as a corrupt NIfTI file rather than
// silently read as something else. Private to the io module.
#pragma once

#include <string>

namespace voxmesh::io {

enum class ImageFormat { kUnknown, kNifti, kNrrd, kMeta, kVista };

// ASCII lower case (extensions and header keywords).
std::string to_lower(std::string s);

// Lower-case extension with ".gz" kept together with the one before it (".nii.gz").
std::string lower_extension(const std::string& path);

// `text` quoted from a file, with control characters shown as '?', so that an error
// message quoting it stays one line (found by the fuzzer: CR inside header values).
std::string printable(const std::string& text);

// The format of a lower-case extension as lower_extension returns it.
ImageFormat format_of(const std::string& ext);

// "NIfTI/Analyze", "NRRD", ...: for messages.
const char* format_name(ImageFormat f);

}  // namespace voxmesh::io
