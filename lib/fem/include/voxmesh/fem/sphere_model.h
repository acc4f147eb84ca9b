// Multi-layer sphere models (shared/docs/validation.md): concentric shells around a
// centre, each with a radial and a tangential conductivity (equal: isotropic).
#pragma once

#include <array>
#include <vector>

#include "voxmesh/core/status.h"

namespace voxmesh::fem {

struct ShellModel {
  // Shell outer radii in mm, strictly increasing; shell k is R_{k-1} < r < R_k, R_{-1} = 0.
  std::vector<double> radii_mm;
  // Conductivities in S/m per shell, > 0. Anisotropic shells: tensor
  // sigma_radial r r^T + sigma_tangential (I - r r^T), r the unit radial direction.
  std::vector<double> sigma_radial;
  std::vector<double> sigma_tangential;
  std::array<double, 3> centre_mm{0, 0, 0};

  int num_shells() const { return static_cast<int>(radii_mm.size()); }
  bool isotropic() const;
  // The shell r (mm, distance from the centre) lies in: the first k with r < R_k, or
  // num_shells() beyond the outer radius.
  int shell_of(double r_mm) const;
  // kInvalidArgument naming the first violation (sizes, order, positivity, finiteness).
  Status validate() const;
};

// Radii 78 / 80 / 86 / 92 mm (brain / CSF / skull / scalp), 0.33 / 1.79 / 0.01 / 0.43 S/m.
ShellModel standard_four_shell();
// Brain / skull / scalp with the CSF merged into the brain, so no shell vanishes at 4 mm
// voxels: radii 80 / 86 / 92 mm, 0.33 / 0.01 / 0.43 S/m.
ShellModel standard_three_shell();
// Radial:tangential anisotropy `ratio` (tangential = ratio x radial) in shell `shell`,
// keeping the product sigma_r sigma_t^2 equal to the isotropic sigma^3 (Wolters' volume
// constraint): sigma_r = sigma / ratio^(2/3), sigma_t = sigma ratio^(1/3).
ShellModel with_anisotropic_shell(ShellModel model, int shell, double ratio);

}  // namespace voxmesh::fem
