#include "voxmesh/pipeline/marching_producer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "voxmesh/core/timer.h"
#include "voxmesh/mesh/operations.h"
#include "voxmesh/optimize/label_surfaces.h"
#include "voxmesh/voxel/brick_grid.h"
#include "voxmesh/voxel/lattice.h"

namespace voxmesh::pipeline {

Status MarchingMeshOptions::validate() const {
  if (element == voxel::ElementType::kHex) {
    return Status::error(ErrorCode::kInvalidArgument,
                         "marching tetrahedra cuts tetrahedra: use --element tet5 or tet6");
  }
  VOXMESH_RETURN_IF_ERROR(octree.validate());
  VOXMESH_RETURN_IF_ERROR(marching.validate());
  if (!(sigma_voxels >= 0 && sigma_voxels <= 10)) {
    return Status::error(
        ErrorCode::kInvalidArgument,
        "boundary sigma must be in [0, 10] voxels, got " + std::to_string(sigma_voxels));
  }
  return Status::ok();
}

namespace {

// A label the image does not use, for the background cells whose nodes are mixed.
Result<Label> unused_label(const image::LabelImage& image) {
  std::vector<char> used(static_cast<std::size_t>(kMaxLabel) + 1, 0);
  for (Label l : image.labels()) used[l] = 1;
  for (std::int64_t l = kMaxLabel; l > 0; --l) {
    if (!used[static_cast<std::size_t>(l)]) return static_cast<Label>(l);
  }
  return Status::error(ErrorCode::kInvalidArgument, "the image uses every label value");
}

// The voxel-centre lattice as a label image of its cells: cell (i, j, k) lies between the
// voxel centres i-1 and i along each axis (clamped at the border, where the cell is the
// half voxel up to the border plane). Label: 0 when all 8 nodes are background, the
// label when all 8 share one and the cell is not on the border, `mixed` otherwise.
image::LabelImage dual_cells(const image::LabelImage& image, Label mixed) {
  const auto& n = image.size();
  const std::array<std::int64_t, 3> size{n[0] + 1, n[1] + 1, n[2] + 1};
  auto geometry = image::ImageGeometry::axis_aligned(size, Eigen::Vector3d::Ones());
  image::LabelImage cells(*geometry);  // sizes come from a valid image
  tbb::parallel_for(std::int64_t{0}, size[2], [&](std::int64_t k) {
    for (std::int64_t j = 0; j < size[1]; ++j) {
      for (std::int64_t i = 0; i < size[0]; ++i) {
        const bool border = i == 0 || j == 0 || k == 0 || i == n[0] || j == n[1] || k == n[2];
        Label first = 0;
        bool uniform = true, tissue = false;
        for (int c = 0; c < 8; ++c) {
          const std::int64_t x = std::clamp<std::int64_t>(i - 1 + (c & 1), 0, n[0] - 1);
          const std::int64_t y = std::clamp<std::int64_t>(j - 1 + (c >> 1 & 1), 0, n[1] - 1);
          const std::int64_t z = std::clamp<std::int64_t>(k - 1 + (c >> 2), 0, n[2] - 1);
          const Label l = image.at(x, y, z);
          if (c == 0) first = l;
          uniform &= l == first;
          tissue |= l != kBackground;
        }
        cells.at(i, j, k) = !tissue ? kBackground : (uniform && !border ? first : mixed);
      }
    }
  });
  return cells;
}

// Where g (negative at 0, positive at 1) changes sign on [0, 1]: Illinois regula falsi.
template <class G>
double root_on_edge(const G& g) {
  double a = 0, b = 1, ga = g(0.0), gb = g(1.0);
  if (ga >= 0 && gb > 0) return 0;  // the field puts the whole edge on the far side
  if (ga < 0 && gb <= 0) return 1;
  if (ga >= 0 && gb <= 0) return 0.5;
  int side = 0;
  double x = 0.5;
  for (int it = 0; it < 30 && b - a > 1e-4; ++it) {
    x = (a * gb - b * ga) / (gb - ga);
    const double gx = g(x);
    if (gx == 0) return x;
    if (gx < 0) {
      a = x, ga = gx;
      if (side == -1) gb /= 2;
      side = -1;
    } else {
      b = x, gb = gx;
      if (side == 1) ga /= 2;
      side = 1;
    }
  }
  return x;
}

}  // namespace

Result<MarchingProduct> produce_marching_mesh(const image::LabelImage& image,
                                              const MarchingMeshOptions& options,
                                              const ProgressCallback& progress) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  PhaseTimer timer;
  std::vector<Label> mesh_labels;
  {
    std::vector<char> used(static_cast<std::size_t>(kMaxLabel) + 1, 0);
    for (Label l : image.labels()) used[l] = 1;
    for (std::int64_t l = 1; l <= kMaxLabel; ++l) {
      if (used[static_cast<std::size_t>(l)]) mesh_labels.push_back(static_cast<Label>(l));
    }
  }
  if (mesh_labels.empty()) {
    return Status::error(ErrorCode::kEmptyLabels, "the image has no non-background voxel to mesh");
  }
  auto mixed = unused_label(image);
  if (!mixed) return mixed.status();

  report_progress(progress, "background", 0.0);
  const image::LabelImage cells = dual_cells(image, *mixed);
  voxel::BrickOptions bricks;
  auto grid = voxel::BrickGrid::create(cells, bricks);
  if (!grid) return grid.status();

  MarchingProduct out;
  mesh::Mesh background;
  if (options.octree.graded()) {
    voxel::OctreeOptions octree = options.octree;
    octree.label_max_level[*mixed] = 0;
    auto tree = voxel::CellOctree::build(*grid, octree);
    if (!tree) return tree.status();
    const auto element = options.element == voxel::ElementType::kTet5 ? voxel::GradedElement::kTet5
                                                                      : voxel::GradedElement::kTet6;
    auto graded = voxel::emit_graded_elements(*grid, *tree, element);
    if (!graded) return graded.status();
    out.octree = tree->report();
    out.graded = graded->report;
    background = std::move(graded->mesh);
    background.points = std::move(graded->nodes.lattice.positions);
  } else {
    auto lattice = voxel::number_lattice_nodes(*grid);
    if (!lattice) return lattice.status();
    auto emitted = voxel::emit_brick_elements(*grid, *lattice, options.element, false);
    if (!emitted) return emitted.status();
    background = std::move(*emitted);
    background.points = std::move(lattice->positions);
  }
  out.background_tets = background.num_cells();
  timer.lap("background");

  // Lattice point l of the cell image is voxel centre l - 1 (corner coordinate l - 1/2),
  // clamped onto the border planes; its label is that voxel's.
  const auto& n = image.size();
  const std::int64_t num_nodes = background.num_points();
  std::vector<Label> node_labels(static_cast<std::size_t>(num_nodes));
  std::vector<std::uint8_t> planes(static_cast<std::size_t>(num_nodes), 0);
  tbb::parallel_for(std::int64_t{0}, num_nodes, [&](std::int64_t v) {
    double* p = background.points.data() + 3 * v;
    std::int64_t voxel[3];
    std::uint8_t bits = 0;
    for (int a = 0; a < 3; ++a) {
      const std::int64_t l = std::llround(p[a]);
      voxel[a] = std::clamp<std::int64_t>(l - 1, 0, n[a] - 1);
      p[a] = std::clamp(static_cast<double>(l) - 0.5, 0.0, static_cast<double>(n[a]));
      if (l == 0) bits |= std::uint8_t(1u << (2 * a));
      if (l == n[a] + 1) bits |= std::uint8_t(2u << (2 * a));
    }
    node_labels[static_cast<std::size_t>(v)] = image.at(voxel[0], voxel[1], voxel[2]);
    planes[static_cast<std::size_t>(v)] = bits;
  });

  // Cut fractions from the pair fields.
  report_progress(progress, "fields", 0.2);
  const auto edges = boundary::find_cut_edges(background, node_labels);
  std::vector<optimize::LabelPair> pairs;
  pairs.reserve(edges.size());
  for (const auto& e : edges) {
    const Label a = node_labels[e[0]], b = node_labels[e[1]];
    pairs.push_back({std::min(a, b), std::max(a, b)});
  }
  tbb::parallel_sort(pairs.begin(), pairs.end());
  pairs.erase(std::unique(pairs.begin(), pairs.end()), pairs.end());
  optimize::LabelSurfaceOptions surface;
  surface.smoothing_voxels = options.sigma_voxels;
  auto fields = optimize::label_pair_fields(image, mesh_labels, pairs, surface);
  if (!fields) return fields.status();
  out.label_pairs = static_cast<std::int64_t>(pairs.size());
  timer.lap("fields");

  report_progress(progress, "cuts", 0.5);
  const image::ImageGeometry& g = image.geometry();
  std::vector<double> fractions(edges.size());
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, edges.size(), 1024), [&](const auto& r) {
    for (std::size_t k = r.begin(); k != r.end(); ++k) {
      const Index u = edges[k][0], v = edges[k][1];
      const Label lu = node_labels[u], lv = node_labels[v];
      const optimize::LabelPair key{std::min(lu, lv), std::max(lu, lv)};
      const std::size_t f = static_cast<std::size_t>(
          std::lower_bound(pairs.begin(), pairs.end(), key) - pairs.begin());
      const optimize::SurfaceField& field = *(*fields)[f];
      const double sign = lu == key[0] ? 1.0 : -1.0;  // phi_ab < 0 inside a
      const double* pu = background.point(u);
      const double* pv = background.point(v);
      auto phi = [&](double t) {
        const Eigen::Vector3d index(pu[0] + t * (pv[0] - pu[0]) - 0.5,
                                    pu[1] + t * (pv[1] - pu[1]) - 0.5,
                                    pu[2] + t * (pv[2] - pu[2]) - 0.5);
        const Eigen::Vector3d x = g.index_to_physical(index);
        return sign * field.value(x.data(), nullptr);
      };
      fractions[k] = root_on_edge(phi);
    }
  });
  timer.lap("cuts");

  report_progress(progress, "march", 0.6);
  auto marched = boundary::march_tetrahedra(background, node_labels, edges, fractions,
                                            options.marching, planes);
  if (!marched) return marched.status();
  background = {};
  out.marching = marched->report;
  out.mesh = std::move(marched->mesh);
  timer.lap("march");

  // Slice order (z, y, x of the voxel-corner position), then physical coordinates.
  mesh::Mesh& m = out.mesh;
  const std::int64_t points = m.num_points();
  std::vector<Index> order(static_cast<std::size_t>(points));
  std::iota(order.begin(), order.end(), 0);
  tbb::parallel_sort(order.begin(), order.end(), [&](Index a, Index b) {
    const double* p = m.point(a);
    const double* q = m.point(b);
    if (p[2] != q[2]) return p[2] < q[2];
    if (p[1] != q[1]) return p[1] < q[1];
    if (p[0] != q[0]) return p[0] < q[0];
    return a < b;
  });
  std::vector<Index> new_of_old(static_cast<std::size_t>(points));
  for (std::int64_t i = 0; i < points; ++i)
    new_of_old[static_cast<std::size_t>(order[i])] = Index(i);
  VOXMESH_RETURN_IF_ERROR(mesh::permute_nodes(m, new_of_old));
  const Eigen::Matrix3d mat = g.index_to_physical_matrix();
  tbb::parallel_for(std::int64_t{0}, points, [&](std::int64_t i) {
    double* p = m.points.data() + 3 * i;
    const Eigen::Vector3d x =
        g.origin() + mat * Eigen::Vector3d(p[0] - 0.5, p[1] - 0.5, p[2] - 0.5);
    p[0] = x[0], p[1] = x[1], p[2] = x[2];
  });
  if (g.is_mirrored()) {
    for (std::int64_t c = 0; c < m.num_cells(); ++c)
      std::swap(m.cell_nodes(c)[1], m.cell_nodes(c)[2]);
  }
  timer.lap("coordinates");
  out.phase_seconds = timer.phases();
  return out;
}

}  // namespace voxmesh::pipeline
