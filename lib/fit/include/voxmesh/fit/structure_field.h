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

#include <limits>
#include <memory>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/optimize/surface_field.h"

namespace voxmesh::fit {

// The field of the 3-D cells of `label` in `mesh` (copied: the field does not refer to
// `mesh`), flat at -max_depth_mm (zero gradient) deeper inside than that: an exclusion
// against it pushes out only shallow overlaps. Measured on the OAI knee 9001104, where the
// fitted tibia lies up to 3.7 mm inside the medial tibial cartilage's label: without a
// limit that cartilage's repair stalls against those nodes (Dice 0.806 with label
// exclusion -> 0.737). kEmptyLabels when there is no such cell; kInvalidArgument for a
// non-finite node or a limit that is not positive.
Result<std::shared_ptr<const optimize::SurfaceField>> structure_surface_field(
    const mesh::Mesh& mesh, Label label,
    double max_depth_mm = std::numeric_limits<double>::infinity());

}  // namespace voxmesh::fit
