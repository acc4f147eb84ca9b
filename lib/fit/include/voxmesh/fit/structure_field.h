// A fitted structure as a surface field for the optimiser (optimize/surface_field.h): the
// signed distance to the boundary of its cells, negative inside. fit_knee excludes each
// structure from the structures fitted before it through these fields rather than through
// their labels: two structures sharing a label interface (a cartilage on its bone) are
// each fitted to their own smoothed label field, and those two disagree at the interface
// by up to a few tenths of a mm (measured on the fitted synthetic knee, seed 1: cartilage
// nodes 0.51 mm inside the fitted femur, femur nodes 0.31 mm inside the cartilage).
//
// Inside / outside and the distance are those of measure_interpenetration (score.h): the
// cells split into tets, the boundary faces into triangles. The gradient is the unit
// vector from the nearest boundary point (its triangle's outward normal on the surface):
// exact wherever the nearest point is unique.
#pragma once

#include <memory>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/optimize/surface_field.h"

namespace voxmesh::fit {

// The field of the 3-D cells of `label` in `mesh` (copied: the field does not refer to
// `mesh`). kEmptyLabels when there is none; kInvalidArgument for a non-finite node.
Result<std::shared_ptr<const optimize::SurfaceField>> structure_surface_field(
    const mesh::Mesh& mesh, Label label);

}  // namespace voxmesh::fit
