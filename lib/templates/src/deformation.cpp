#include "voxmesh/templates/deformation.h"

#include <cmath>
#include <string>

namespace voxmesh::templates {

namespace {

const double kInvSqrtE = std::exp(-0.5);  // max of q exp(-q^2 / 2), at q = 1

bool finite3(const Eigen::Vector3d& v) { return v.allFinite(); }

}  // namespace

double rng_uniform(std::mt19937_64& rng) {
  // 53 random mantissa bits: exactly representable, in [0, 1).
  return static_cast<double>(rng() >> 11) * 0x1.0p-53;
}

double rng_uniform(std::mt19937_64& rng, double lo, double hi) {
  return lo + (hi - lo) * rng_uniform(rng);
}

Eigen::Vector3d rng_unit_vector(std::mt19937_64& rng) {
  // Uniform in the unit ball by rejection from the cube, then normalised: uniform on the
  // sphere. Points too near the centre are rejected too (normalisation precision).
  for (;;) {
    const Eigen::Vector3d p(rng_uniform(rng, -1, 1), rng_uniform(rng, -1, 1),
                            rng_uniform(rng, -1, 1));
    const double n2 = p.squaredNorm();
    if (n2 <= 1 && n2 > 1e-6) return p / std::sqrt(n2);
  }
}

Status DeformationOptions::validate() const {
  auto bad = [](const std::string& m) { return Status::error(ErrorCode::kInvalidArgument, m); };
  if (count < 0 || count > 1000) return bad("deformation count must be in 0..1000");
  if (!(max_displacement_mm >= 0) || !std::isfinite(max_displacement_mm)) {
    return bad("deformation max displacement must be a finite number >= 0 mm");
  }
  if (!(gradient_bound >= 0 && gradient_bound <= 0.9)) {
    return bad("deformation gradient bound must be in [0, 0.9] (invertibility needs < 1)");
  }
  if (!(min_width_mm > 0) || !std::isfinite(max_width_mm) || !(max_width_mm >= min_width_mm)) {
    return bad("deformation widths must satisfy 0 < min <= max (mm)");
  }
  return Status::ok();
}

Eigen::Vector3d Deformation::displacement(const Eigen::Vector3d& x) const {
  Eigen::Vector3d d = Eigen::Vector3d::Zero();
  for (const auto& t : terms_) {
    const double r2 = (x - t.centre).squaredNorm();
    d += t.amplitude * std::exp(-r2 / (2 * t.width * t.width));
  }
  return d;
}

Eigen::Matrix3d Deformation::gradient(const Eigen::Vector3d& x) const {
  Eigen::Matrix3d g = Eigen::Matrix3d::Zero();
  for (const auto& t : terms_) {
    const Eigen::Vector3d r = x - t.centre;
    const double s2 = t.width * t.width;
    const double e = std::exp(-r.squaredNorm() / (2 * s2));
    g -= t.amplitude * r.transpose() * (e / s2);
  }
  return g;
}

Result<Eigen::Vector3d> Deformation::to_phantom(const Eigen::Vector3d& y,
                                                double tolerance_mm) const {
  const double lip = gradient_bound();
  if (!(lip < 1)) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "deformation is not invertible by fixed-point iteration: gradient "
                         "bound " +
                             std::to_string(lip) + " >= 1");
  }
  // x_{n+1} = y - d(x_n); |x_{n+1} - x*| <= lip / (1 - lip) |x_{n+1} - x_n|.
  const double step_tolerance = lip > 0 ? tolerance_mm * (1 - lip) / lip : 0;
  Eigen::Vector3d x = y - displacement(y);
  for (int it = 0; it < 200; ++it) {
    const Eigen::Vector3d next = y - displacement(x);
    const double step = (next - x).norm();
    x = next;
    if (step <= step_tolerance) return x;
  }
  if (lip == 0) return x;
  return Status::error(ErrorCode::kInternal, "deformation inverse did not converge");
}

double Deformation::gradient_bound() const {
  double sum = 0;
  for (const auto& t : terms_) sum += t.amplitude.norm() / t.width;
  return kInvSqrtE * sum;
}

double Deformation::displacement_bound() const {
  double sum = 0;
  for (const auto& t : terms_) sum += t.amplitude.norm();
  return sum;
}

Deformation Deformation::transformed(const Eigen::Matrix3d& rotation,
                                     const Eigen::Vector3d& shift) const {
  std::vector<RadialBasisTerm> terms = terms_;
  for (auto& t : terms) {
    t.centre = rotation * t.centre + shift;
    t.amplitude = rotation * t.amplitude;
  }
  return Deformation(std::move(terms));
}

nlohmann::json Deformation::to_json() const {
  nlohmann::json terms = nlohmann::json::array();
  for (const auto& t : terms_) {
    terms.push_back({{"centre", {t.centre.x(), t.centre.y(), t.centre.z()}},
                     {"amplitude", {t.amplitude.x(), t.amplitude.y(), t.amplitude.z()}},
                     {"width", t.width}});
  }
  return {{"type", "gaussian_rbf"},
          {"direction", "phantom_to_template"},
          {"formula", "x_template = x + sum_k amplitude_k exp(-|x - centre_k|^2 / (2 width_k^2))"},
          {"terms", terms},
          {"gradient_bound", gradient_bound()},
          {"displacement_bound_mm", displacement_bound()}};
}

Result<Deformation> Deformation::from_json(const nlohmann::json& json) {
  auto bad = [](const std::string& m) {
    return Status::error(ErrorCode::kInvalidArgument, "deformation: " + m);
  };
  if (!json.is_object() || !json.contains("terms") || !json["terms"].is_array()) {
    return bad("expected an object with a \"terms\" array");
  }
  std::vector<RadialBasisTerm> terms;
  for (const auto& j : json["terms"]) {
    RadialBasisTerm t;
    auto vec = [&](const char* key, Eigen::Vector3d* v) {
      if (!j.is_object() || !j.contains(key) || !j[key].is_array() || j[key].size() != 3) {
        return false;
      }
      for (int i = 0; i < 3; ++i) {
        if (!j[key][i].is_number()) return false;
        (*v)[i] = j[key][i].get<double>();
      }
      return finite3(*v);
    };
    if (!vec("centre", &t.centre)) return bad("term centre: expected 3 finite numbers");
    if (!vec("amplitude", &t.amplitude)) return bad("term amplitude: expected 3 finite numbers");
    if (!j.contains("width") || !j["width"].is_number() || !(j["width"].get<double>() > 0)) {
      return bad("term width: expected a number > 0");
    }
    t.width = j["width"].get<double>();
    terms.push_back(t);
  }
  return Deformation(std::move(terms));
}

Result<Deformation> make_random_deformation(const DeformationOptions& options, const Box& region,
                                            std::mt19937_64& rng) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  std::vector<RadialBasisTerm> terms(options.count);
  for (auto& t : terms) {
    for (int i = 0; i < 3; ++i) t.centre[i] = rng_uniform(rng, region.lo[i], region.hi[i]);
    t.width = rng_uniform(rng, options.min_width_mm, options.max_width_mm);
    const Eigen::Vector3d dir = rng_unit_vector(rng);
    t.amplitude = dir * rng_uniform(rng);
  }
  Deformation raw(terms);
  const double lip = raw.gradient_bound();
  const double disp = raw.displacement_bound();
  double scale = 0;
  if (lip > 0 && disp > 0) {
    scale = std::min(options.gradient_bound / lip, options.max_displacement_mm / disp);
  }
  for (auto& t : terms) t.amplitude *= scale;
  return Deformation(std::move(terms));
}

}  // namespace voxmesh::templates
