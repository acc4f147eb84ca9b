// The meniscus pre-mesh: a structured hexahedral mesh swept along the ring, the
// "interpolation scheme in parameter space" of the SimBio design. Node (i, j, k) sits at
// the parametric coordinates (meniscus.h)
//     tau = i / n_theta,  rho = rho0 + (1 - rho0) j / n_radial,  eta = k / n_height
// mapped by meniscus_local_point and the frame, so every node lies exactly on the
// template's solid and every boundary node exactly on its surface.
//
//   cross-section at angle t (one ring of n_radial x n_height cells):
//         eta=1 (femoral) ..----+
//            ..---+----+----|   |    the columns are vertical (constant rho), the rows
//     +---+----+----+----+--|   |    fan from the tibial (eta = 0) to the femoral
//     |   |    |    |    |  |   |    (eta = 1) face, so every cell is a trapezoid whose
//     +---+----+----+----+--+---+    corners sit on the section's straight edges
//   inner rim (rho=0)   eta=0 (tibial)   outer rim (rho=1)
//
// Theta = 360: the ring closes; the node column i = n_theta is column 0 (no duplicate
// nodes, no horn faces). n_theta is always even, so tet5's alternating split matches
// across the seam (hex_split.h).
//
// Straight chords: between two node columns the hexahedra are trilinear, so a slab of
// angle D = Theta / n_theta has sin(D) / D of the true slab's volume (exactly, for a
// section that does not vary with t: the trilinear map's Jacobian is r sin D instead of
// r D); the mesh volume is below Pappus' volume by about D^2 / 6 (0.13% at D = 5 deg).
//
// A thin inner rim: where h_inner(t) is below min_inner_height_mm somewhere, the radial
// parametrisation starts at rho0 > 0, chosen so that the inner rim of the mesh is at least
// that high everywhere (rho0 = 0 otherwise: the defaults). This cuts off the tip of the
// wedge (a volume of about rho0^2 times the section's top triangle, reported as
// volume_cut_mm3) instead of making hexahedra with a collapsed edge; with h_inner = 0
// the tip would otherwise be an edge where all height layers meet.
//
// Orientation: hex local axes (x, y, z) are (rho, tau, eta) in a right-handed frame and
// (tau, rho, eta) in a mirrored one, so every volume is positive.
#pragma once

#include <cstdint>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/templates/meniscus.h"

namespace voxmesh::templates {

struct MeniscusMeshOptions {
  // Target edge length (mm): the counts below follow from it where they are 0.
  double size_mm = 1.0;
  // Cells around the ring (rounded up to even), across (radial) and through the height;
  // 0: from size_mm, at least 8, 4 and 3.
  int n_theta = 0;
  int n_radial = 0;
  int n_height = 0;
  // Smallest inner rim height the mesh keeps (mm), see above; > 0.
  double min_inner_height_mm = 0.1;
  // For tets (what mesh_template sets for tet5/tet6): the dihedral angles of a split hex
  // fall with its aspect ratio (the scaled Jacobian of the hex does not), and the sweep's
  // cells are h_inner / n_height high at the inner rim but h_outer / n_height at the
  // outer one. With in-plane spacing s the worse of the two aspects,
  // max(h_outer / (n_height s), n_height s / h_inner), is smallest, sqrt(h_outer /
  // h_inner), when n_height s = g = sqrt(h_inner h_outer) (minimum h_inner, maximum
  // h_outer over t). So n_height = max(3, ceil(g / size_mm)) and s = g / n_height
  // (<= size_mm) replace the counts from size_mm alone.
  bool balance_aspect = false;
  Status validate() const;
};

struct MeniscusMeshInfo {
  int n_theta = 0, n_radial = 0, n_height = 0;
  bool closed = false;
  double rho0 = 0;            // where the radial parametrisation starts
  double volume_cut_mm3 = 0;  // of the cut-off inner tip (0 when rho0 = 0), by quadrature
  // Boundary faces that the common 5-tet view still cuts along their outward diagonal
  // (align_hex_numbering, hex_split.h); 0 expected.
  std::int64_t outward_view_faces = 0;
};

// Hexahedra labelled `label`, point data "param" (tau, rho, eta) and "surface_tags",
// face and node sets NAME_FEMORAL, _TIBIAL, _INNER_RIM, _OUTER_RIM, _HORN_START, _HORN_END
// (surface_tags.h). Errors: the parameters' validate(), option errors, and
// kInvalidArgument for Theta = 360 whose section at t = 2 pi differs from that at 0
// (the ring would not close).
Result<mesh::Mesh> mesh_meniscus(const MeniscusParams& params, const std::string& name, Label label,
                                 const MeniscusMeshOptions& options,
                                 MeniscusMeshInfo* info = nullptr);

}  // namespace voxmesh::templates
