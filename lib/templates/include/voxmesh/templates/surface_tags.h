// Surface tags of template pre-meshes (templates/README.md, "Pre-meshes"): which
// boundary faces and nodes lie on which named part of the template's surface.
//
// For a template NAME with surfaces s_0 .. s_{k-1} (meniscus: femoral, tibial, inner_rim,
// outer_rim, horn_start, horn_end; bones: cartilage_interface, rest; cartilage:
// articular, bone_interface, rest) a mesh carries
//   * face sets NAME_S_i (upper case): every boundary face in exactly one of them;
//   * node sets of the same names: the nodes of those faces (a node may be in several);
//   * point data int32 "surface_tags": bit i set when the node lies on surface i.
// Empty surfaces (a closed ring has no horns) get no sets; their bit is never set.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::templates {

inline constexpr const char* kSurfaceTagsAttribute = "surface_tags";
inline constexpr const char* kParamAttribute = "param";

// Surface names by template type (bit i = entry i).
const std::vector<std::string>& meniscus_surfaces();
const std::vector<std::string>& bone_surfaces();
const std::vector<std::string>& cartilage_surfaces();

// "medial_meniscus" + "femoral" -> "MEDIAL_MENISCUS_FEMORAL".
std::string surface_set_name(const std::string& template_name, const std::string& surface);

// Replaces the mesh's face sets, node sets and "surface_tags" with those of `faces`:
// faces[i] are the boundary faces of surface i (any order; sorted here). kInvalidArgument
// when faces.size() differs from surfaces.size().
Status set_surface_tags(mesh::Mesh* mesh, const std::string& template_name,
                        const std::vector<std::string>& surfaces,
                        std::vector<std::vector<mesh::CellFace>> faces);

// The boundary faces of the mesh, each with its centroid and outward unit normal (world mm).
struct BoundaryFace {
  mesh::CellFace face;
  double centroid[3];
  double normal[3];
};
std::vector<BoundaryFace> boundary_faces(const mesh::Mesh& mesh);

// Tags by a classifier: classify(face) is the surface index of a boundary face.
Status tag_boundary_faces(mesh::Mesh* mesh, const std::string& template_name,
                          const std::vector<std::string>& surfaces,
                          const std::function<int(const BoundaryFace&)>& classify);

// How the face sets cover the boundary: what "every boundary face in exactly one face set"
// counts. ok() when every boundary face is in exactly one set and no set holds another face.
struct SurfaceCoverage {
  std::int64_t boundary_faces = 0;
  std::int64_t untagged = 0;         // boundary faces in no face set
  std::int64_t multiply_tagged = 0;  // boundary faces in two or more
  std::int64_t not_boundary = 0;     // face set entries that are no boundary face
  bool ok() const { return untagged == 0 && multiply_tagged == 0 && not_boundary == 0; }
};
SurfaceCoverage surface_coverage(const mesh::Mesh& mesh);

}  // namespace voxmesh::templates
