// What an ITK exception says, for the Status messages of the modules that catch ITK's
// exceptions at their edge (io, fit): no exception crosses a module boundary.
#pragma once

#include <itkMacro.h>  // itk::ExceptionObject (its own header may not be included directly)

#include <string>

namespace voxmesh::itk_bridge {

// The first line of the exception's description (else of what()) that holds something:
// ITK descriptions span several lines with file/line context, a user needs the reason.
std::string exception_reason(const itk::ExceptionObject& e);

}  // namespace voxmesh::itk_bridge
