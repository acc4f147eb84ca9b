// The structured layer pre-mesh of a cartilage template (cartilage.h): a quad grid of the
// 2-D ray domain, extruded along the rays with n_layers hexahedra through the thickness.
// Node (grid point g, layer k) sits at ray coordinate rho_b(g) + (k / n_layers) t(g): the
// bottom nodes are ON the bone surface (root finding to 1e-10 mm, the exact interface),
// the top nodes on the articular surface.
//
//   femoral: an (s1, s2) grid of the domain rectangle with the notch cells left out; the
//            grid lines include the notch's edges, so the domain is covered exactly;
//   tibial:  a 5-block O-grid of the footprint ellipse (a central rectangle and four
//            blocks out to the rim), built so that the rim blocks meet the central block's
//            corners along the (1, 1) diagonals: no corner angle above 135 degrees.
//
// Output (world mm): uniform hexahedra in VTK order with positive volumes (orientation
// flipped for mirrored frames), label `label`, label_names[label] = name; point data
//   "param" float64 x 3: (s1, s2, depth fraction) -- femoral: s1 mm along the flexion
//           axis, s2 degrees; tibial: the tibia's local (x, y) in mm; depth 0 at the bone,
//           1 at the articular surface;
//   "surface_tags" int32: bit 0 articular, bit 1 bone_interface, bit 2 rest;
// face sets <NAME>_ARTICULAR (top faces), <NAME>_BONE_INTERFACE (bottom faces),
// <NAME>_REST (the domain's side walls), every boundary face in exactly one; node sets
// with the same names (the nodes of those faces).
#pragma once

#include <string>

#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/templates/cartilage.h"

namespace voxmesh::templates {

struct LayerMeshOptions {
  // In-plane target edge length on the bone surface, mm (> 0). The femoral s2 spacing
  // uses the mean bone distance to turn it into an angle.
  double size_mm = 1.5;
  // Hexahedra through the thickness (>= 2).
  int n_layers = 3;
  Status validate() const;
};

// Surface tag bits of cartilage pre-meshes.
inline constexpr int kCartilageArticular = 1;
inline constexpr int kCartilageBoneInterface = 2;
inline constexpr int kCartilageRest = 4;

Result<mesh::Mesh> femoral_cartilage_layer_mesh(const FemoralCartilageParams& p,
                                                const std::string& name, Label label,
                                                const LayerMeshOptions& options);
Result<mesh::Mesh> tibial_cartilage_layer_mesh(const TibialCartilageParams& p,
                                               const std::string& name, Label label,
                                               const LayerMeshOptions& options);

}  // namespace voxmesh::templates
