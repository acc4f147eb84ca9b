#include "voxmesh/templates/parameters.h"

#include <Eigen/SVD>
#include <cmath>

namespace voxmesh::templates {

namespace {

void append_quadratic(std::vector<ShapeParameter>* out, const std::string& key,
                      const std::array<double, 3>& q, double a_lower, double a_upper) {
  // Bounds for the coefficients of q(t) = a + b t + c t^2 over up to 2 pi rad: a spans the
  // adult range, b and c allow a change of the order of the value itself around the ring.
  out->push_back({key + "[0]", q[0], a_lower, a_upper});
  out->push_back({key + "[1]", q[1], -a_upper / 2, a_upper / 2});
  out->push_back({key + "[2]", q[2], -a_upper / 8, a_upper / 8});
}

std::vector<ShapeParameter> meniscus_parameters(const MeniscusParams& m) {
  std::vector<ShapeParameter> p;
  p.push_back({"angle_deg", m.angle_deg, 90, 360});
  append_quadratic(&p, "r_inner", m.r_inner, 2, 40);
  append_quadratic(&p, "r_outer", m.r_outer, 5, 60);
  append_quadratic(&p, "h_inner", m.h_inner, 0, 10);
  append_quadratic(&p, "h_outer", m.h_outer, 1, 20);
  return p;
}

void scale_lengths(MeniscusParams* m, double s) {
  for (auto* q : {&m->r_inner, &m->r_outer, &m->h_inner, &m->h_outer}) {
    for (double& c : *q) c *= s;
  }
}

}  // namespace

std::vector<ShapeParameter> shape_parameters(const Template& t) {
  if (const auto* m = std::get_if<MeniscusParams>(&t.params)) return meniscus_parameters(*m);
  return {};
}

Status set_shape_parameters(Template* t, const std::vector<double>& values) {
  const std::size_t n = shape_parameters(*t).size();
  if (values.size() != n) {
    return Status::error(ErrorCode::kInvalidArgument,
                         std::string(template_type_name(t->params)) + " '" + t->name +
                             "': expected " + std::to_string(n) + " shape parameters, got " +
                             std::to_string(values.size()));
  }
  if (auto* m = std::get_if<MeniscusParams>(&t->params)) {
    MeniscusParams next = *m;
    next.angle_deg = values[0];
    for (int i = 0; i < 3; ++i) {
      next.r_inner[i] = values[1 + i];
      next.r_outer[i] = values[4 + i];
      next.h_inner[i] = values[7 + i];
      next.h_outer[i] = values[10 + i];
    }
    if (auto s = next.validate(); !s) {
      return Status::error(ErrorCode::kInvalidArgument, "'" + t->name + "': " + s.message());
    }
    *m = next;
    return Status::ok();
  }
  return Status::ok();
}

Template transformed(const Template& t, const Eigen::Affine3d& rigid_or_similarity) {
  const Eigen::Matrix3d a = rigid_or_similarity.linear();
  const double s = std::cbrt(std::fabs(a.determinant()));
  // Orthogonal polar factor U V^T of the SVD A = U S V^T (keeps a reflection).
  Eigen::JacobiSVD<Eigen::Matrix3d> svd(a, Eigen::ComputeFullU | Eigen::ComputeFullV);
  const Eigen::Matrix3d r = svd.matrixU() * svd.matrixV().transpose();
  auto move_frame = [&](Frame* f) {
    f->origin = rigid_or_similarity * f->origin;
    f->u = (r * f->u).normalized();
    f->v = (r * f->v).normalized();
    f->w = (r * f->w).normalized();
  };
  Template out = t;
  if (auto* m = std::get_if<MeniscusParams>(&out.params)) {
    move_frame(&m->frame);
    scale_lengths(m, s);
  }
  return out;
}

}  // namespace voxmesh::templates
