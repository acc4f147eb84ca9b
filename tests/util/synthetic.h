// Synthetic label images for tests: small, each stressing one property of a mesher.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "voxmesh/image/label_image.h"

namespace voxmesh::testutil {

struct NamedImage {
  std::string name;
  image::LabelImage image;
};

// Image of the given size, spacing and direction (columns), origin (o0,o1,o2), all background.
image::LabelImage blank(int nx, int ny, int nz, Eigen::Vector3d spacing = Eigen::Vector3d::Ones(),
                        Eigen::Matrix3d direction = Eigen::Matrix3d::Identity(),
                        Eigen::Vector3d origin = Eigen::Vector3d::Zero());

// A rotation about an oblique axis (det +1) and a mirrored frame (det -1).
Eigen::Matrix3d oblique_rotation();
Eigen::Matrix3d mirrored_frame();

// The corpus: single voxel, touching labels, nested spheres, one-voxel sheet,
// edge-only contact, corner-only contact, anisotropic spacing, oblique and mirrored
// frames, labels touching the image border.
std::vector<NamedImage> corpus();

// Path of a shared real image, or "" when shared/ is absent (tests then skip).
std::string shared_real(const std::string& relative);

}  // namespace voxmesh::testutil
