#include "image_format.h"

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace voxmesh::io {

namespace fs = std::filesystem;

std::string to_lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

std::string lower_extension(const std::string& path) {
  const std::string name = to_lower(fs::path(path).filename().string());
  std::size_t dot = name.rfind('.');
  if (dot == std::string::npos || dot == 0) return "";
  if (name.compare(dot, std::string::npos, ".gz") == 0 && dot > 0) {
    std::size_t prev = name.rfind('.', dot - 1);
    if (prev != std::string::npos && prev != 0) return name.substr(prev);
  }
  return name.substr(dot);
}

std::string printable(const std::string& text) {
  std::string out = text;
  for (char& c : out) {
    if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) c = '?';
  }
  return out;
}

ImageFormat format_of(const std::string& ext) {
  if (ext == ".nii" || ext == ".nii.gz" || ext == ".hdr" || ext == ".img" || ext == ".img.gz") {
    return ImageFormat::kNifti;
  }
  if (ext == ".nrrd" || ext == ".nhdr") return ImageFormat::kNrrd;
  if (ext == ".mha" || ext == ".mhd") return ImageFormat::kMeta;
  if (ext == ".v") return ImageFormat::kVista;
  return ImageFormat::kUnknown;
}

const char* format_name(ImageFormat f) {
  switch (f) {
    case ImageFormat::kNifti:
      return "NIfTI/Analyze";
    case ImageFormat::kNrrd:
      return "NRRD";
    case ImageFormat::kMeta:
      return "MetaImage";
    case ImageFormat::kVista:
      return "Vista";
    case ImageFormat::kUnknown:
      break;
  }
  return "unknown";
}

}  // namespace voxmesh::io
