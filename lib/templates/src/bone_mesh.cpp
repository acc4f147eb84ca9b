// The bones' pre-mesh by the voxel path (premesh.h, mesh_bone).
#include <memory>
#include <string>
#include <vector>

#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/templates/premesh.h"
#include "voxmesh/templates/surface_tags.h"
#include "voxmesh/templates/voxelise.h"

namespace voxmesh::templates {

Result<mesh::Mesh> mesh_bone(const Template& bone, const TemplateMeshOptions& options,
                             const std::vector<Template>& cartilages) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  const double voxel = options.size_mm / options.bone_e_min;
  VoxeliseOptions vo;
  vo.voxel_mm = voxel;
  vo.supersample = options.bone_supersample;
  vo.margin_mm = 2 * options.size_mm;
  auto vox = voxelise({bone}, vo);
  if (!vox) return vox.status();

  pipeline::VoxelMeshOptions po;
  po.bricks.e_min = options.bone_e_min;
  po.element = options.element;
  po.shift.surface_factor = options.bone_shift;
  po.label_names[bone.label] = bone.name;
  auto meshed = pipeline::mesh_label_image(vox->image, po);
  if (!meshed) return meshed.status();
  mesh::Mesh mesh = std::move(meshed->mesh);
  mesh.label_names[bone.label] = bone.name;

  std::vector<std::unique_ptr<Shape>> shapes;
  for (const auto& c : cartilages) shapes.push_back(make_shape(c));
  const double probes[3] = {0.25 * voxel, 0.5 * voxel, 1.0 * voxel};
  VOXMESH_RETURN_IF_ERROR(
      tag_boundary_faces(&mesh, bone.name, bone_surfaces(), [&](const BoundaryFace& f) {
        for (double d : probes) {
          const Eigen::Vector3d p(f.centroid[0] + d * f.normal[0], f.centroid[1] + d * f.normal[1],
                                  f.centroid[2] + d * f.normal[2]);
          for (const auto& s : shapes)
            if (s->inside(p)) return 0;
        }
        return 1;
      }));
  return mesh;
}

}  // namespace voxmesh::templates
