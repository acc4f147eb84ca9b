#include "voxmesh/fem/sphere_model.h"

#include <cmath>
#include <string>

namespace voxmesh::fem {

bool ShellModel::isotropic() const {
  for (std::size_t k = 0; k < sigma_radial.size() && k < sigma_tangential.size(); ++k) {
    if (sigma_radial[k] != sigma_tangential[k]) return false;
  }
  return true;
}

int ShellModel::shell_of(double r_mm) const {
  for (int k = 0; k < num_shells(); ++k) {
    if (r_mm < radii_mm[k]) return k;
  }
  return num_shells();
}

Status ShellModel::validate() const {
  auto bad = [](const std::string& m) { return Status::error(ErrorCode::kInvalidArgument, m); };
  if (radii_mm.empty()) return bad("sphere model: no shells");
  if (sigma_radial.size() != radii_mm.size() || sigma_tangential.size() != radii_mm.size()) {
    return bad("sphere model: " + std::to_string(radii_mm.size()) + " radii but " +
               std::to_string(sigma_radial.size()) + " radial and " +
               std::to_string(sigma_tangential.size()) + " tangential conductivities");
  }
  for (int k = 0; k < num_shells(); ++k) {
    const std::string shell = "sphere model: shell " + std::to_string(k + 1);
    if (!std::isfinite(radii_mm[k]) || radii_mm[k] <= 0) return bad(shell + ": radius must be > 0");
    if (k > 0 && radii_mm[k] <= radii_mm[k - 1]) {
      return bad(shell + ": radii must increase strictly");
    }
    if (!std::isfinite(sigma_radial[k]) || sigma_radial[k] <= 0 ||
        !std::isfinite(sigma_tangential[k]) || sigma_tangential[k] <= 0) {
      return bad(shell + ": conductivities must be finite and > 0 S/m");
    }
  }
  for (double c : centre_mm) {
    if (!std::isfinite(c)) return bad("sphere model: centre must be finite");
  }
  return Status::ok();
}

ShellModel standard_four_shell() {
  ShellModel m;
  m.radii_mm = {78, 80, 86, 92};
  m.sigma_radial = {0.33, 1.79, 0.01, 0.43};
  m.sigma_tangential = m.sigma_radial;
  return m;
}

ShellModel standard_three_shell() {
  ShellModel m;
  m.radii_mm = {80, 86, 92};
  m.sigma_radial = {0.33, 0.01, 0.43};
  m.sigma_tangential = m.sigma_radial;
  return m;
}

ShellModel with_anisotropic_shell(ShellModel model, int shell, double ratio) {
  if (shell < 0 || shell >= model.num_shells() || !(ratio > 0)) return model;
  const double sigma = model.sigma_radial[shell];
  model.sigma_radial[shell] = sigma / std::cbrt(ratio * ratio);
  model.sigma_tangential[shell] = sigma * std::cbrt(ratio);
  return model;
}

}  // namespace voxmesh::fem
