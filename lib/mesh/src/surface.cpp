#include "voxmesh/mesh/surface.h"

#include <algorithm>
#include <cmath>
#include <map>
#include <tuple>

#include "voxmesh/mesh/topology.h"

namespace voxmesh::mesh {

Result<Mesh> extract_surface(const Mesh& volume, const SurfaceOptions& options) {
  if (volume.dimension() != 3) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "the mesh has no volume cells to take surfaces from");
  }
  std::vector<char> wanted(static_cast<std::size_t>(kMaxLabel) + 1, options.labels.empty());
  for (Label l : options.labels) wanted[l] = 1;
  const NodeCells inc = node_cells(volume);
  const FaceTable table = build_faces(volume, inc, FaceSelection::kBoundaryAndInterface);

  Mesh out;
  std::vector<std::int32_t> other;
  std::vector<Index> new_id(static_cast<std::size_t>(volume.num_points()), -1);
  std::vector<Index> old_node;
  auto emit = [&](const Face& f, int side, Label label, Label other_label) {
    const std::array<Index, 4> nodes = face_nodes(volume, f, side);
    const int n = face_size(volume, f);
    Index v[4];
    for (int i = 0; i < n; ++i) {
      Index& id = new_id[nodes[i]];
      if (id < 0) {
        id = static_cast<Index>(old_node.size());
        old_node.push_back(nodes[i]);
      }
      v[i] = id;
    }
    out.add_cell(polygon_type(n), v, label);
    other.push_back(other_label);
  };
  for (const Face& f : table.faces) {
    const Label a = volume.labels[f.cell[0]];
    if (f.boundary()) {
      if (wanted[a]) emit(f, 0, a, kBackground);
      continue;
    }
    const Label b = volume.labels[f.cell[1]];
    if (options.interfaces) {
      // Once, from the smaller label's side.
      const bool a_small = a < b;
      const Label lo = a_small ? a : b, hi = a_small ? b : a;
      if (wanted[lo] || wanted[hi]) emit(f, a_small ? 0 : 1, lo, hi);
    } else {
      if (wanted[a]) emit(f, 0, a, b);
      if (wanted[b]) emit(f, 1, b, a);
    }
  }
  if (out.num_cells() == 0) {
    return Status::error(ErrorCode::kEmptyLabels, "no surface face bounds the selected labels");
  }
  // Nodes in increasing volume id, so the output does not depend on face order.
  std::vector<Index> order(old_node.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<Index>(i);
  std::sort(order.begin(), order.end(),
            [&](Index x, Index y) { return old_node[x] < old_node[y]; });
  std::vector<Index> rank(order.size());
  for (std::size_t r = 0; r < order.size(); ++r) rank[order[r]] = static_cast<Index>(r);
  out.points.resize(3 * old_node.size());
  std::vector<std::int32_t> source(old_node.size());
  for (std::size_t i = 0; i < old_node.size(); ++i) {
    std::copy_n(volume.point(old_node[i]), 3, out.points.begin() + 3 * rank[i]);
    source[rank[i]] = old_node[i];
  }
  for (Index& v : out.connectivity) v = rank[v];
  out.point_data.set(Attribute::int32(kVolumeNodeAttribute, 1, std::move(source)));
  out.cell_data.set(Attribute::int32(kOtherLabelAttribute, 1, std::move(other)));
  return out;
}

Result<std::int64_t> append_surface_cells(Mesh& mesh, Label tag_offset) {
  SurfaceOptions options;
  options.interfaces = true;
  auto surface = extract_surface(mesh, options);
  if (!surface) return surface.status();
  std::vector<char> volume_label(static_cast<std::size_t>(kMaxLabel) + 1, 0);
  Label highest = 0;
  for (Label l : mesh.labels) {
    volume_label[l] = 1;
    highest = std::max(highest, l);
  }
  if (std::int64_t{highest} + tag_offset > kMaxLabel) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "surface tag " + std::to_string(std::int64_t{highest} + tag_offset) +
                             " (label " + std::to_string(highest) + " + " +
                             std::to_string(tag_offset) + ") exceeds 65535");
  }
  const Mesh& s = *surface;
  const std::vector<std::int32_t>& volume_node = s.point_data.find(kVolumeNodeAttribute)->integer;
  const std::int64_t before = mesh.num_cells();
  for (std::int64_t c = 0; c < s.num_cells(); ++c) {
    Index v[4];
    const Index* src = s.cell_nodes(c);
    for (int i = 0; i < s.cell_size(c); ++i) v[i] = volume_node[src[i]];
    mesh.add_cell(s.cell_type(c), v, static_cast<Label>(s.labels[c] + tag_offset));
  }
  const std::int64_t added = mesh.num_cells() - before;
  for (Attribute& a : mesh.cell_data.items()) {
    const std::size_t n = static_cast<std::size_t>(mesh.num_cells() * a.components);
    if (a.type == AttributeType::kFloat64) {
      a.real.resize(n, 0.0);
    } else {
      a.integer.resize(n, 0);
    }
  }
  LabelNames names = mesh.label_names;
  for (const auto& [label, name] : names) {
    const Label tag = static_cast<Label>(label + tag_offset);
    if (label + tag_offset <= kMaxLabel && !volume_label[tag]) {
      std::string surface_name = name.substr(0, 56) + "_surface";
      mesh.label_names.emplace(tag, surface_name);
    }
  }
  return added;
}

namespace {

using P = std::array<double, 3>;

double triple(const double* a, const double* b, const double* c) {
  return a[0] * (b[1] * c[2] - b[2] * c[1]) - a[1] * (b[0] * c[2] - b[2] * c[0]) +
         a[2] * (b[0] * c[1] - b[1] * c[0]);
}

// Flux of x through a face (counter-clockwise nodes): 1/3 of it is the face's share of
// the enclosed volume. A triangle's is exact; a quad is the bilinear patch
// x(u,v) = sum N_i(u,v) p_i, whose integrand x . (x_u x x_v) has degree 2 in each of
// u and v, so 2 x 2 Gauss points integrate it exactly.
double flux(const Mesh& m, const Index* v, int n) {
  if (n == 3) return triple(m.point(v[0]), m.point(v[1]), m.point(v[2])) / 2.0;
  const double g = 0.5 / std::sqrt(3.0);
  double total = 0;
  for (double u : {0.5 - g, 0.5 + g}) {
    for (double w : {0.5 - g, 0.5 + g}) {
      const double N[4] = {(1 - u) * (1 - w), u * (1 - w), u * w, (1 - u) * w};
      const double du[4] = {-(1 - w), (1 - w), w, -w};
      const double dw[4] = {-(1 - u), -u, u, (1 - u)};
      double x[3] = {0, 0, 0}, xu[3] = {0, 0, 0}, xw[3] = {0, 0, 0};
      for (int i = 0; i < 4; ++i) {
        const double* p = m.point(v[i]);
        for (int d = 0; d < 3; ++d) {
          x[d] += N[i] * p[d];
          xu[d] += du[i] * p[d];
          xw[d] += dw[i] * p[d];
        }
      }
      total += 0.25 * triple(x, xu, xw);  // Gauss weights 1/4 on [0,1]^2
    }
  }
  return total;
}

}  // namespace

std::vector<LabelSurface> measure_surfaces(const Mesh& surface, bool interfaces) {
  const Attribute* other = surface.cell_data.find(kOtherLabelAttribute);
  const bool has_other = other != nullptr && other->type == AttributeType::kInt32 &&
                         other->count() == surface.num_cells();
  std::map<Label, LabelSurface> by_label;
  // Directed edges as (label, low id, high id, +1 for low -> high, -1 for the reverse);
  // a closed surface's counts cancel per undirected edge.
  struct EdgeUse {
    Label label;
    Index lo, hi;
    int sign;
  };
  std::vector<EdgeUse> uses;
  auto account = [&](Label label, const Index* v, int n, double sign) {
    LabelSurface& s = by_label[label];
    s.label = label;
    ++s.faces;
    s.enclosed_volume += sign * flux(surface, v, n) / 3.0;
    for (int i = 0; i < n; ++i) {
      Index a = v[i], b = v[(i + 1) % n];
      if (sign < 0) std::swap(a, b);
      uses.push_back(a < b ? EdgeUse{label, a, b, 1} : EdgeUse{label, b, a, -1});
    }
  };
  for (std::int64_t c = 0; c < surface.num_cells(); ++c) {
    if (cell_dimension(surface.cell_type(c)) != 2) continue;
    const Index* v = surface.cell_nodes(c);
    const int n = surface.cell_size(c);
    account(surface.labels[c], v, n, 1.0);
    // A face held once for two labels also bounds the other one, from the other side.
    if (interfaces && has_other && other->integer[c] != kBackground) {
      account(static_cast<Label>(other->integer[c]), v, n, -1.0);
    }
  }
  std::sort(uses.begin(), uses.end(), [](const EdgeUse& x, const EdgeUse& y) {
    return std::tie(x.label, x.lo, x.hi) < std::tie(y.label, y.lo, y.hi);
  });
  for (std::size_t s = 0; s < uses.size();) {
    std::size_t e = s;
    int sum = 0;
    while (e < uses.size() && uses[e].label == uses[s].label && uses[e].lo == uses[s].lo &&
           uses[e].hi == uses[s].hi) {
      sum += uses[e++].sign;
    }
    by_label[uses[s].label].open_edges += std::abs(sum);
    s = e;
  }
  std::vector<LabelSurface> out;
  for (auto& [label, ls] : by_label) {
    ls.closed = ls.open_edges == 0;
    out.push_back(ls);
  }
  return out;
}

}  // namespace voxmesh::mesh
