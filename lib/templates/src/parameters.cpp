#include "voxmesh/templates/parameters.h"

#include <Eigen/SVD>
#include <algorithm>
#include <cmath>
#include <type_traits>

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

// Bones and cartilage (bones.h, cartilage.h): their ParamRef lists, with bounds by kind:
// exponents [2, 12]; positive lengths [v/2, 3v/2] (cartilage thickness at least the
// minimum); local positions v +- 10 mm; angles v +- 30 degrees.
template <class P>
std::vector<ShapeParameter> ref_parameters(const P& params) {
  P copy = params;
  std::vector<ShapeParameter> out;
  for (const ParamRef& r : param_refs(&copy)) {
    const double v = *r.value;
    const bool exponent = r.key.size() >= 8 && r.key.compare(r.key.size() - 8, 8, "exponent") == 0;
    const bool thickness = r.key.rfind("thickness.", 0) == 0;
    if (exponent) {
      out.push_back({r.key, v, 2, 12});
    } else if (thickness) {
      out.push_back({r.key, v, r.positive ? kMinCartilageThickness : 0, std::max(2 * v, 1.0)});
    } else if (r.positive) {
      out.push_back({r.key, v, 0.5 * v, 1.5 * v});
    } else if (r.scales) {
      out.push_back({r.key, v, v - 10, v + 10});
    } else {
      out.push_back({r.key, v, v - 30, v + 30});
    }
  }
  return out;
}

template <class P>
Status set_ref_parameters(P* params, const std::vector<double>& values, const std::string& name) {
  P next = *params;
  const std::vector<ParamRef> refs = param_refs(&next);
  for (std::size_t i = 0; i < refs.size(); ++i) *refs[i].value = values[i];
  if (auto s = next.validate(); !s) {
    return Status::error(ErrorCode::kInvalidArgument, "'" + name + "': " + s.message());
  }
  *params = next;
  return Status::ok();
}

}  // namespace

std::vector<ShapeParameter> shape_parameters(const Template& t) {
  if (const auto* m = std::get_if<MeniscusParams>(&t.params)) return meniscus_parameters(*m);
  return std::visit(
      [](const auto& p) -> std::vector<ShapeParameter> {
        using P = std::decay_t<decltype(p)>;
        if constexpr (std::is_same_v<P, MeniscusParams>) {
          return {};
        } else {
          return ref_parameters(p);
        }
      },
      t.params);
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
  return std::visit(
      [&](auto& p) -> Status {
        using P = std::decay_t<decltype(p)>;
        if constexpr (std::is_same_v<P, MeniscusParams>) {
          return Status::ok();
        } else {
          return set_ref_parameters(&p, values, t->name);
        }
      },
      t->params);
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
  std::visit(
      [&](auto& p) {
        using P = std::decay_t<decltype(p)>;
        if constexpr (!std::is_same_v<P, MeniscusParams>) {
          move_frame(params_frame(&p));
          scale_param_refs(param_refs(&p), s);
          // A cartilage's bone copy scales with it (its frame moved above).
          if constexpr (std::is_same_v<P, FemoralCartilageParams> ||
                        std::is_same_v<P, TibialCartilageParams>) {
            scale_param_refs(param_refs(&p.bone), s);
          }
        }
      },
      out.params);
  return out;
}

}  // namespace voxmesh::templates
