#include "voxmesh/templates/meniscus_mesh.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "voxmesh/templates/hex_split.h"
#include "voxmesh/templates/surface_tags.h"

namespace voxmesh::templates {
namespace {

constexpr int kRef[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                            {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
constexpr int kSamples = 256;  // samples of t for maxima of the quadratics (sizes only)

struct Section {
  double ri, ro, hi, ho;
};
Section section_at(const MeniscusParams& m, double t) {
  return {quadratic(m.r_inner.data(), t), quadratic(m.r_outer.data(), t),
          quadratic(m.h_inner.data(), t), quadratic(m.h_outer.data(), t)};
}

// First moment about the ring axis of the section's part rho in [0, rho0] (Pappus).
double tip_moment(const Section& s, double rho0) {
  const double rc = s.ri + rho0 * (s.ro - s.ri);
  const double hc = s.hi + rho0 * (s.ho - s.hi);
  return s.hi * (rc * rc - s.ri * s.ri) / 2 + (hc - s.hi) * (rc - s.ri) * (2 * rc + s.ri) / 6;
}

}  // namespace

Status MeniscusMeshOptions::validate() const {
  if (!(size_mm > 0) || !std::isfinite(size_mm))
    return Status::error(ErrorCode::kInvalidArgument, "meniscus mesh: size must be > 0 mm");
  if (n_theta < 0 || n_radial < 0 || n_height < 0 || n_theta > 100000 || n_radial > 10000 ||
      n_height > 10000)
    return Status::error(ErrorCode::kInvalidArgument,
                         "meniscus mesh: cell counts must be 0 (from the size) or positive");
  if (!(min_inner_height_mm > 0))
    return Status::error(ErrorCode::kInvalidArgument,
                         "meniscus mesh: min_inner_height_mm must be > 0");
  return Status::ok();
}

Result<mesh::Mesh> mesh_meniscus(const MeniscusParams& m, const std::string& name, Label label,
                                 const MeniscusMeshOptions& options, MeniscusMeshInfo* info) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  VOXMESH_RETURN_IF_ERROR(m.validate());
  const double theta = m.angle_rad();
  const bool closed = std::abs(m.angle_deg - 360.0) < 1e-9;
  if (closed) {
    const Section a = section_at(m, 0), b = section_at(m, theta);
    const double tol = 1e-9 * std::max(1.0, a.ro);
    if (std::abs(a.ri - b.ri) > tol || std::abs(a.ro - b.ro) > tol || std::abs(a.hi - b.hi) > tol ||
        std::abs(a.ho - b.ho) > tol)
      return Status::error(ErrorCode::kInvalidArgument,
                           "meniscus '" + name +
                               "': angle_deg = 360 but the section at t = 2 pi differs from "
                               "that at t = 0, so the ring does not close");
  }
  // Sizes and the thin-rim start rho0 from samples of the section.
  double max_height = 0, max_width = 0, max_arc = 0, rho0 = 0;
  double min_inner = std::numeric_limits<double>::infinity();
  for (int s = 0; s <= kSamples; ++s) {
    const Section c = section_at(m, theta * s / kSamples);
    max_height = std::max(max_height, c.ho);
    max_width = std::max(max_width, c.ro - c.ri);
    max_arc = std::max(max_arc, 0.5 * (c.ri + c.ro) * theta);
    min_inner = std::min(min_inner, std::max(c.hi, options.min_inner_height_mm));
    if (c.hi < options.min_inner_height_mm) {
      if (c.ho <= options.min_inner_height_mm * 1.01)
        return Status::error(ErrorCode::kInvalidArgument,
                             "meniscus '" + name + "': h_outer is below the mesh's smallest " +
                                 "inner rim height " + std::to_string(options.min_inner_height_mm) +
                                 " mm");
      rho0 = std::max(rho0, (options.min_inner_height_mm * 1.01 - c.hi) / (c.ho - c.hi));
    }
  }
  rho0 = std::min(rho0, 0.5);
  double h = options.size_mm;
  int nh_auto = std::max(3, static_cast<int>(std::ceil(max_height / h - 1e-9)));
  if (options.balance_aspect) {
    const double g = std::sqrt(min_inner * max_height);
    nh_auto = std::max(3, static_cast<int>(std::ceil(g / h - 1e-9)));
    h = std::min(h, g / nh_auto);
  }
  int nt = options.n_theta > 0 ? options.n_theta
                               : std::max(8, static_cast<int>(std::ceil(max_arc / h - 1e-9)));
  nt += nt & 1;
  const int nr = options.n_radial > 0
                     ? options.n_radial
                     : std::max(4, static_cast<int>(std::ceil((1 - rho0) * max_width / h - 1e-9)));
  const int nh = options.n_height > 0 ? options.n_height : nh_auto;
  const int columns = closed ? nt : nt + 1;
  const std::int64_t nodes = static_cast<std::int64_t>(columns) * (nr + 1) * (nh + 1);
  const std::int64_t cells = static_cast<std::int64_t>(nt) * nr * nh;
  if (nodes > kMaxIndex || cells * 8 > kMaxIndex)
    return Status::error(ErrorCode::kTooLarge, "meniscus '" + name + "': too many cells");

  const auto p = meniscus_parameter_vector(m);
  mesh::Mesh out;
  out.points.resize(static_cast<std::size_t>(3 * nodes));
  std::vector<double> param(static_cast<std::size_t>(3 * nodes));
  auto node_id = [&](int i, int j, int k) {
    return static_cast<Index>(j +
                              (nr + 1) * (k + (nh + 1) * static_cast<std::int64_t>(i % columns)));
  };
  for (int i = 0; i < columns; ++i)
    for (int k = 0; k <= nh; ++k)
      for (int j = 0; j <= nr; ++j) {
        const double tau = static_cast<double>(i) / nt;
        const double rho = j == nr ? 1.0 : rho0 + (1 - rho0) * j / nr;
        const double eta = static_cast<double>(k) / nh;
        const Eigen::Vector3d w = m.frame.to_world(meniscus_local_point(p.data(), tau, rho, eta));
        const Index id = node_id(i, j, k);
        for (int d = 0; d < 3; ++d) out.points[3 * id + d] = w[d];
        param[3 * id] = tau;
        param[3 * id + 1] = rho;
        param[3 * id + 2] = eta;
      }
  // Hex local axis d -> parametric axis (0 tau, 1 rho, 2 eta).
  const bool mirrored = m.frame.mirrored();
  const int axis_of[3] = {mirrored ? 0 : 1, mirrored ? 1 : 0, 2};
  const auto& hex = mesh::cell_info(mesh::CellType::kHexahedron);
  // Each local face: its parametric axis and side.
  int face_axis[6], face_side[6];
  for (int f = 0; f < 6; ++f)
    for (int d = 0; d < 3; ++d) {
      bool same = true;
      for (int k = 1; k < 4; ++k)
        same &= kRef[hex.faces[f].nodes[k]][d] == kRef[hex.faces[f].nodes[0]][d];
      if (same) {
        face_axis[f] = axis_of[d];
        face_side[f] = kRef[hex.faces[f].nodes[0]][d];
      }
    }
  out.set_uniform(mesh::CellType::kHexahedron);
  out.connectivity.reserve(static_cast<std::size_t>(8 * cells));
  out.labels.reserve(static_cast<std::size_t>(cells));
  // Surface order of meniscus_surfaces(): femoral, tibial, inner, outer, horn_start, horn_end.
  std::vector<std::vector<mesh::CellFace>> faces(meniscus_surfaces().size());
  for (int i = 0; i < nt; ++i)
    for (int k = 0; k < nh; ++k)
      for (int j = 0; j < nr; ++j) {
        const Index cell = static_cast<Index>(out.num_cells());
        Index v[8];
        for (int c = 0; c < 8; ++c) {
          int q[3];  // (tau, rho, eta) offsets
          for (int d = 0; d < 3; ++d) q[axis_of[d]] = kRef[c][d];
          v[c] = node_id(i + q[0], j + q[1], k + q[2]);
        }
        out.add_cell(mesh::CellType::kHexahedron, v, label);
        const int at[3] = {i, j, k}, last[3] = {nt - 1, nr - 1, nh - 1};
        for (int f = 0; f < 6; ++f) {
          const int a = face_axis[f], s = face_side[f];
          if (at[a] != (s ? last[a] : 0)) continue;
          int surface = -1;
          if (a == 2) surface = s ? 0 : 1;
          if (a == 1) surface = s ? 3 : 2;
          if (a == 0 && !closed) surface = s ? 5 : 4;
          if (surface >= 0) faces[surface].push_back({cell, static_cast<std::int8_t>(f)});
        }
      }
  out.point_data.set(mesh::Attribute::float64(kParamAttribute, 3, std::move(param)));
  out.label_names[label] = name;
  VOXMESH_RETURN_IF_ERROR(set_surface_tags(&out, name, meniscus_surfaces(), std::move(faces)));
  // The common 5-tet view of the hexahedra (meshio, the referee) inside the femoral face.
  auto outward = align_hex_numbering(&out);
  if (!outward) return outward.status();
  if (info) {
    info->n_theta = nt;
    info->n_radial = nr;
    info->n_height = nh;
    info->closed = closed;
    info->rho0 = rho0;
    double cut = 0;
    if (rho0 > 0) {  // Simpson over t
      const int n = 2 * kSamples;
      for (int s = 0; s <= n; ++s) {
        const double w = (s == 0 || s == n) ? 1 : (s & 1) ? 4 : 2;
        cut += w * tip_moment(section_at(m, theta * s / n), rho0);
      }
      cut *= theta / n / 3;
    }
    info->volume_cut_mm3 = cut;
    info->outward_view_faces = *outward;
  }
  return out;
}

}  // namespace voxmesh::templates
