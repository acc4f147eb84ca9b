#include "voxmesh/validate/image_agreement.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_reduce.h>

#include <algorithm>
#include <cmath>
#include <utility>

#include "voxmesh/mesh/topology.h"
#include "voxmesh/quality/report.h"

namespace voxmesh::validate {

namespace {

// Keeps the kMaxOffenders lowest ids of two ascending lists.
void merge_first(std::vector<std::int64_t>& a, const std::vector<std::int64_t>& b) {
  std::vector<std::int64_t> out(a.size() + b.size());
  std::merge(a.begin(), a.end(), b.begin(), b.end(), out.begin());
  if (out.size() > static_cast<std::size_t>(kMaxOffenders)) out.resize(kMaxOffenders);
  a = std::move(out);
}

}  // namespace

CentroidAgreement check_centroid_labels(const mesh::Mesh& mesh, const image::LabelImage& image) {
  const auto& g = image.geometry();
  constexpr std::size_t kMaxFirst = kMaxOffenders;
  auto check_range = [&](const tbb::blocked_range<std::int64_t>& r, CentroidAgreement a) {
    for (std::int64_t c = r.begin(); c != r.end(); ++c) {
      const Index* v = mesh.cell_nodes(c);
      const int n = mesh.cell_size(c);
      Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
      for (int i = 0; i < n; ++i) centroid += Eigen::Map<const Eigen::Vector3d>(mesh.point(v[i]));
      centroid /= n;
      const Eigen::Vector3d idx = g.physical_to_index(centroid);
      ++a.cells;
      std::int64_t ijk[3];
      bool inside = idx.allFinite();
      for (int d = 0; d < 3 && inside; ++d) {
        const double rounded = std::floor(idx[d] + 0.5);
        inside = rounded >= 0 && rounded < static_cast<double>(g.size()[d]);
        ijk[d] = inside ? static_cast<std::int64_t>(rounded) : 0;
      }
      if (!inside) {
        ++a.outside_image;
        if (a.first_outside.size() < kMaxFirst) a.first_outside.push_back(c);
        continue;
      }
      if (image.at(ijk[0], ijk[1], ijk[2]) != mesh.labels[c]) {
        ++a.wrong_label;
        if (a.first_wrong_label.size() < kMaxFirst) a.first_wrong_label.push_back(c);
      }
    }
    return a;
  };
  return tbb::parallel_reduce(tbb::blocked_range<std::int64_t>(0, mesh.num_cells(), 1 << 14),
                              CentroidAgreement{}, check_range,
                              [](CentroidAgreement a, const CentroidAgreement& b) {
                                a.cells += b.cells;
                                a.outside_image += b.outside_image;
                                a.wrong_label += b.wrong_label;
                                merge_first(a.first_outside, b.first_outside);
                                merge_first(a.first_wrong_label, b.first_wrong_label);
                                return a;
                              });
}

std::map<Label, LabelVolume> compare_label_volumes(const mesh::Mesh& mesh,
                                                   const image::LabelImage& image) {
  std::map<Label, LabelVolume> out;
  const auto q = quality::measure_quality(mesh);
  for (const auto& s : q.per_label) out[s.label].mesh = s.volume;
  for (auto [label, count] : image::label_counts(image)) {
    if (label != kBackground) out[label].image = count * image.geometry().voxel_volume();
  }
  return out;
}

SphereInterfaceError sphere_interface_error(const mesh::Mesh& mesh, const Eigen::Vector3d& centre,
                                            const std::vector<double>& radii, double unit_mm) {
  const std::int64_t np = mesh.num_points();
  // Smallest and largest label around each node; outer-surface nodes get label N + 1.
  std::vector<int> lo(static_cast<std::size_t>(np), 1 << 30), hi(static_cast<std::size_t>(np), 0);
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    const Index* v = mesh.cell_nodes(c);
    for (int i = 0; i < mesh.cell_size(c); ++i) {
      lo[v[i]] = std::min<int>(lo[v[i]], mesh.labels[c]);
      hi[v[i]] = std::max<int>(hi[v[i]], mesh.labels[c]);
    }
  }
  const int outside = static_cast<int>(radii.size()) + 1;
  const mesh::FaceTable boundary =
      mesh::build_faces(mesh, mesh::node_cells(mesh), mesh::FaceSelection::kBoundary);
  for (const mesh::Face& f : boundary.faces) {
    for (Index n : mesh::face_nodes(mesh, f))
      if (n >= 0) hi[n] = outside;
  }
  SphereInterfaceError e;
  double sum = 0, sum2 = 0;
  for (std::int64_t p = 0; p < np; ++p) {
    if (hi[p] == lo[p] || lo[p] < 1 || lo[p] > static_cast<int>(radii.size())) continue;
    const double r = (Eigen::Map<const Eigen::Vector3d>(mesh.point(p)) - centre).norm();
    const double d = std::abs(r - radii[static_cast<std::size_t>(lo[p] - 1)]) / unit_mm;
    ++e.nodes;
    sum += d;
    sum2 += d * d;
    e.max = std::max(e.max, d);
  }
  if (e.nodes) {
    e.mean = sum / e.nodes;
    e.rms = std::sqrt(sum2 / e.nodes);
  }
  return e;
}

}  // namespace voxmesh::validate
