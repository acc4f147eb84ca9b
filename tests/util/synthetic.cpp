#include "util/synthetic.h"

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>

namespace voxmesh::testutil {

image::LabelImage blank(int nx, int ny, int nz, Eigen::Vector3d spacing, Eigen::Matrix3d direction,
                        Eigen::Vector3d origin) {
  auto g = image::ImageGeometry::create({nx, ny, nz}, spacing, origin, direction);
  return image::LabelImage(g.value());
}

Eigen::Matrix3d oblique_rotation() {
  return Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
}

Eigen::Matrix3d mirrored_frame() {
  Eigen::Matrix3d m = oblique_rotation();
  m.col(0) *= -1;
  return m;
}

std::vector<NamedImage> corpus() {
  std::vector<NamedImage> out;
  {
    auto im = blank(3, 3, 3);
    im.at(1, 1, 1) = 1;
    out.push_back({"single_voxel", im});
  }
  {
    auto im = blank(4, 3, 3);
    for (int k = 0; k < 3; ++k)
      for (int j = 0; j < 3; ++j)
        for (int i = 0; i < 4; ++i) im.at(i, j, k) = i < 2 ? 1 : 2;
    out.push_back({"touching_labels", im});
  }
  {
    auto im = blank(14, 14, 14, Eigen::Vector3d(1.0, 1.0, 1.0), Eigen::Matrix3d::Identity(),
                    Eigen::Vector3d(-6.5, -6.5, -6.5));
    for (int k = 0; k < 14; ++k)
      for (int j = 0; j < 14; ++j)
        for (int i = 0; i < 14; ++i) {
          double r =
              std::sqrt((i - 6.5) * (i - 6.5) + (j - 6.5) * (j - 6.5) + (k - 6.5) * (k - 6.5));
          im.at(i, j, k) = r < 3 ? 1 : r < 4.5 ? 2 : r < 6.2 ? 3 : 0;
        }
    out.push_back({"nested_spheres", im});
  }
  {
    auto im = blank(5, 5, 5);
    for (int k = 0; k < 5; ++k)
      for (int i = 0; i < 5; ++i) im.at(i, 2, k) = 4;
    out.push_back({"one_voxel_sheet", im});
  }
  {
    auto im = blank(4, 4, 3);
    im.at(1, 1, 1) = 1;
    im.at(2, 2, 1) = 1;  // shares only an edge with (1,1,1)
    out.push_back({"edge_contact", im});
  }
  {
    auto im = blank(4, 4, 4);
    im.at(1, 1, 1) = 3;
    im.at(2, 2, 2) = 3;  // shares only a corner
    im.at(2, 1, 1) = 5;  // a second label also at that corner's neighbourhood
    out.push_back({"corner_contact", im});
  }
  {
    auto im = blank(6, 5, 4, Eigen::Vector3d(0.5, 1.25, 2.0));
    for (int k = 1; k < 4; ++k)
      for (int j = 0; j < 4; ++j)
        for (int i = 1; i < 6; ++i) im.at(i, j, k) = (i + j) % 3 == 0 ? 2 : 1;
    out.push_back({"anisotropic", im});
  }
  for (int mirrored = 0; mirrored < 2; ++mirrored) {
    auto im = blank(5, 6, 4, Eigen::Vector3d(0.7, 0.9, 1.3),
                    mirrored ? mirrored_frame() : oblique_rotation(), Eigen::Vector3d(10, -20, 5));
    for (int k = 0; k < 4; ++k)
      for (int j = 0; j < 6; ++j)
        for (int i = 0; i < 5; ++i) im.at(i, j, k) = (i + 2 * j + k) % 4;
    out.push_back({mirrored ? "mirrored" : "oblique", im});
  }
  {
    auto im = blank(3, 3, 3);
    for (auto& l : im.labels()) l = 7;  // every voxel labelled, touching all borders
    im.at(1, 1, 1) = 8;
    out.push_back({"full_border", im});
  }
  return out;
}

std::string shared_real(const std::string& relative) {
  std::string p = std::string(VOXMESH_SHARED_DATA) + "/" + relative;
  return std::filesystem::exists(p) ? p : std::string();
}

}  // namespace voxmesh::testutil
