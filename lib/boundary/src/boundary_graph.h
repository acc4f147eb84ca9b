// What boundary smoothing and sliver repair share (private): the roles of nodes on the
// boundary and the material interfaces of a tet mesh, the neighbours they are smoothed
// over, the oriented surface triangles for normals, the image border planes a node must
// stay in, and the tet measure of the guards. Roles as in boundary_smoothing.h.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "voxmesh/boundary/boundary_smoothing.h"
#include "voxmesh/core/status.h"
#include "voxmesh/core/types.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/mesh/topology.h"
#include "voxmesh/quality/metrics.h"

namespace voxmesh::boundary::detail {

using Vec3 = std::array<double, 3>;
inline Vec3 cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
inline double dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

enum class NodeRole : std::uint8_t { kInterior, kSurface, kCurve, kFixed };
// How the image border constrains a node: kPlane: the component along `direction` (the
// plane's normal) is removed; kLine: only the component along `direction` (a box edge) is
// kept.
enum class Freedom : std::uint8_t { kFree, kPlane, kLine };

struct BoundaryGraph {
  std::vector<NodeRole> role;       // #points
  std::vector<std::int64_t> start;  // CSR over the neighbours (surface and curve nodes)
  std::vector<Index> neighbours;
  // The boundary and interface triangles, each wound so that its normal points from the
  // smaller label of its pair to the larger (the outside counting as label 0): summed
  // around a surface node they give its normal.
  std::vector<std::array<Index, 3>> triangles;
  std::vector<std::int32_t> pair;  // #points: a surface node's pair id, else -1
  std::int32_t num_pairs = 0;
  std::vector<char> non_tet;  // #points: the node is in a cell that is not a tet
  std::vector<Freedom> freedom;
  std::vector<Vec3> direction;
  std::int64_t border_nodes = 0;  // surface nodes held in a border plane or on a box edge
};

// kInvalidArgument naming `what` for a mesh that is not 3-D or node masks whose size is
// neither #points nor 0.
Status check_input(const mesh::Mesh& mesh, const BorderPlanes& planes, const char* what);

// `planes`: empty node masks, or #points (check_input).
BoundaryGraph build_boundary_graph(const mesh::Mesh& mesh, const mesh::NodeCells& incidence,
                                   const BorderPlanes& planes);

// Area-weighted surface normals (twice the triangle areas, from g.triangles at the
// current positions), summed into normal[slot[v]] for every triangle node v with
// slot[v] >= 0; `normal` is set to zero first.
void surface_normals(const mesh::Mesh& mesh, const BoundaryGraph& g,
                     const std::vector<std::int32_t>& slot, std::vector<Vec3>& normal);

// The step s with the node's border constraint applied.
Vec3 constrain_to_border(const BoundaryGraph& g, Index p, Vec3 s);

// The key (quality/metrics.h) of a dihedral angle: decreasing in the angle.
double key_of_angle(double deg);

// The keys and 6x volume of tet c with node `moved` at `at` (moved -1: as it is).
inline quality::TetKeys keys_with(const mesh::Mesh& mesh, std::int64_t c, Index moved,
                                  const double* at) {
  const Index* t = mesh.cell_nodes(c);
  const double* p[4];
  for (int i = 0; i < 4; ++i) p[i] = t[i] == moved ? at : mesh.point(t[i]);
  return quality::tet_keys(p[0], p[1], p[2], p[3]);
}

}  // namespace voxmesh::boundary::detail
