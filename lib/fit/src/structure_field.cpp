#include "voxmesh/fit/structure_field.h"

#include <cmath>
#include <string>
#include <utility>
#include <vector>

#include "score_geometry.h"
#include "voxmesh/mesh/cell_type.h"
#include "voxmesh/mesh/operations.h"

namespace voxmesh::fit {

namespace {

using score_detail::Vec3;

class StructureField final : public optimize::SurfaceField {
 public:
  StructureField(mesh::Mesh mesh, Label label, double max_depth)
      : mesh_(std::move(mesh)),
        label_(label),
        max_depth_(max_depth),
        inside_(mesh_, all_cells(mesh_)),
        surface_(score_detail::boundary_triangles(mesh_, all_cells(mesh_))) {}

  double value(const double* x, double* gradient) const override {
    const Vec3 p(x[0], x[1], x[2]);
    Vec3 q;
    std::int32_t t = -1;
    const double d = surface_.closest(p, &q, &t);
    const bool in = inside_.contains(p);  // checks the cells' box first
    if (in && d > max_depth_) {
      // Deeper than the limit: flat (a fit's error, not pushed out).
      if (gradient != nullptr) gradient[0] = gradient[1] = gradient[2] = 0;
      return -max_depth_;
    }
    if (gradient != nullptr) {
      Vec3 g;
      if (d > 1e-12) {
        g = (p - q) / d;
        if (in) g = -g;
      } else {
        // On the surface: the triangle's outward normal (faces are wound outward).
        const score_detail::Triangle& tri = surface_.triangles()[t];
        g = (tri[1] - tri[0]).cross(tri[2] - tri[0]);
        const double n = g.norm();
        g = n > 0 ? Vec3(g / n) : Vec3(1, 0, 0);
      }
      for (int k = 0; k < 3; ++k) gradient[k] = g[k];
    }
    return in ? -d : d;
  }

  std::string description() const override {
    return "fitted mesh of label " + std::to_string(label_);
  }

 private:
  static std::vector<std::int64_t> all_cells(const mesh::Mesh& m) {
    std::vector<std::int64_t> c(static_cast<std::size_t>(m.num_cells()));
    for (std::int64_t i = 0; i < m.num_cells(); ++i) c[i] = i;
    return c;
  }

  mesh::Mesh mesh_;  // before the locator, which refers to it
  Label label_;
  double max_depth_;
  score_detail::CellLocator inside_;
  score_detail::TriangleDistance surface_;
};

}  // namespace

Result<std::shared_ptr<const optimize::SurfaceField>> structure_surface_field(
    const mesh::Mesh& mesh, Label label, double max_depth_mm) {
  if (!(max_depth_mm > 0)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "structure field: the depth limit must be positive");
  }
  std::vector<char> keep(static_cast<std::size_t>(mesh.num_cells()), 0);
  bool any = false;
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    keep[c] = mesh.labels[c] == label && mesh::cell_dimension(mesh.cell_type(c)) == 3;
    any = any || keep[c];
  }
  if (!any) {
    return Status::error(
        ErrorCode::kEmptyLabels,
        "structure field: the mesh has no volume cell of label " + std::to_string(label));
  }
  auto part = mesh::extract_cells(mesh, keep);
  if (!part) return part.status();
  for (const double v : part->mesh.points) {
    if (!std::isfinite(v)) {
      return Status::error(ErrorCode::kInvalidArgument,
                           "structure field: a node coordinate is not finite");
    }
  }
  // Only the geometry: attributes and sets are not needed.
  mesh::Mesh geometry;
  geometry.points = std::move(part->mesh.points);
  for (std::int64_t c = 0; c < part->mesh.num_cells(); ++c)
    geometry.add_cell(part->mesh.cell_type(c), part->mesh.cell_nodes(c), label);
  return std::shared_ptr<const optimize::SurfaceField>(
      std::make_shared<StructureField>(std::move(geometry), label, max_depth_mm));
}

}  // namespace voxmesh::fit
