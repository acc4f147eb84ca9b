#include "voxmesh/itk/exception.h"

#include <sstream>

namespace voxmesh::itk_bridge {

namespace {

std::string first_line(const std::string& text) {
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    std::size_t b = line.find_first_not_of(" \t");
    if (b != std::string::npos) return line.substr(b);
  }
  return text;
}

}  // namespace

std::string exception_reason(const itk::ExceptionObject& e) {
  const char* d = e.GetDescription();
  return first_line(d != nullptr && *d != '\0' ? std::string(d) : std::string(e.what()));
}

}  // namespace voxmesh::itk_bridge
