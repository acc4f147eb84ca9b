#include "voxmesh/pipeline/marching_producer.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "voxel_coordinates.h"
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

// Label pairs that share a voxel face somewhere in the image (every label with itself).
// Pairs that never do are kept apart by the separating background below.
class TouchingPairs {
 public:
  explicit TouchingPairs(const image::LabelImage& image) {
    std::vector<char> used(static_cast<std::size_t>(kMaxLabel) + 1, 0);
    for (Label l : image.labels()) used[l] = 1;
    index_.assign(used.size(), -1);
    for (std::size_t l = 0; l < used.size(); ++l) {
      if (used[l]) index_[l] = count_++;
    }
    touch_.assign(static_cast<std::size_t>(count_) * count_, 0);
    for (int i = 0; i < count_; ++i) touch_[static_cast<std::size_t>(i) * count_ + i] = 1;
    const auto& n = image.size();
    for (std::int64_t k = 0; k < n[2]; ++k) {
      for (std::int64_t j = 0; j < n[1]; ++j) {
        for (std::int64_t i = 0; i < n[0]; ++i) {
          const Label a = image.at(i, j, k);
          if (i + 1 < n[0]) mark(a, image.at(i + 1, j, k));
          if (j + 1 < n[1]) mark(a, image.at(i, j + 1, k));
          if (k + 1 < n[2]) mark(a, image.at(i, j, k + 1));
        }
      }
    }
  }
  bool touch(Label a, Label b) const {
    return touch_[static_cast<std::size_t>(index_[a]) * count_ + index_[b]] != 0;
  }

 private:
  void mark(Label a, Label b) {
    if (a == b) return;
    touch_[static_cast<std::size_t>(index_[a]) * count_ + index_[b]] = 1;
    touch_[static_cast<std::size_t>(index_[b]) * count_ + index_[a]] = 1;
  }
  std::vector<int> index_;
  int count_ = 0;
  std::vector<char> touch_;
};

// VTK hex corner offsets, the cell's faces as corner quads in cyclic order (the Kuhn
// diagonal of each is q0-q2: from its lowest to its highest corner) and the Kuhn tets.
constexpr int kCorner[8][3] = {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}, {0, 1, 0},
                               {0, 0, 1}, {1, 0, 1}, {1, 1, 1}, {0, 1, 1}};
constexpr int kFaceQuads[6][4] = {{0, 1, 2, 3}, {4, 5, 6, 7}, {0, 1, 5, 4},
                                  {3, 2, 6, 7}, {0, 3, 7, 4}, {1, 2, 6, 5}};
constexpr int kKuhnTets[6][4] = {{0, 1, 2, 6}, {0, 1, 5, 6}, {0, 3, 2, 6},
                                 {0, 3, 7, 6}, {0, 4, 5, 6}, {0, 4, 7, 6}};

struct Background {
  mesh::Mesh tets;  // points: voxel-corner coordinates
  std::vector<Label> node_labels;
  std::vector<std::uint8_t> planes;
  std::int64_t centre_cells = 0;  // cells split as cones from a centre node
  std::int64_t conflicts = 0;     // edges left between labels that share no voxel face
};

// The separating tet6 background: cells between voxel centres (and the border planes),
// split by Kuhn where that joins no two labels that never share a voxel face; otherwise
// each face takes the diagonal that avoids such a pair (face-local, so neighbours agree)
// and the cell becomes cones from a centre node whose label shares a face with every
// label of the cell. No tet then holds two labels that never touch in the image, so
// marching cannot make them touch: a one-voxel layer stays closed.
Result<Background> separating_background(const image::LabelImage& image) {
  const auto& n = image.size();
  const std::array<std::int64_t, 3> lat{n[0] + 2, n[1] + 2, n[2] + 2};
  const std::int64_t lattice_points = lat[0] * lat[1] * lat[2];
  const TouchingPairs pairs(image);
  auto voxel_label = [&](std::int64_t li, std::int64_t lj, std::int64_t lk) {
    return image.at(std::clamp<std::int64_t>(li - 1, 0, n[0] - 1),
                    std::clamp<std::int64_t>(lj - 1, 0, n[1] - 1),
                    std::clamp<std::int64_t>(lk - 1, 0, n[2] - 1));
  };
  auto lattice_index = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return i + lat[0] * (j + lat[1] * k);
  };
  // Per z-slab of cells: its tets (lattice ids, or -(1 + local centre) for centre nodes),
  // centre positions and labels.
  struct Slab {
    std::vector<std::array<std::int64_t, 4>> tets;
    std::vector<std::array<double, 3>> centres;
    std::vector<Label> centre_labels;
    std::int64_t centre_cells = 0, conflicts = 0;
  };
  std::vector<Slab> slabs(static_cast<std::size_t>(n[2] + 1));
  auto pos = [&](int a, std::int64_t l) {
    return std::clamp(static_cast<double>(l) - 0.5, 0.0, static_cast<double>(n[a]));
  };
  tbb::parallel_for(std::int64_t{0}, n[2] + 1, [&](std::int64_t ck) {
    Slab& slab = slabs[static_cast<std::size_t>(ck)];
    for (std::int64_t cj = 0; cj <= n[1]; ++cj) {
      for (std::int64_t ci = 0; ci <= n[0]; ++ci) {
        std::int64_t id[8];
        Label label[8];
        bool tissue = false;
        for (int c = 0; c < 8; ++c) {
          const std::int64_t li = ci + kCorner[c][0], lj = cj + kCorner[c][1],
                             lk = ck + kCorner[c][2];
          id[c] = lattice_index(li, lj, lk);
          label[c] = voxel_label(li, lj, lk);
          tissue |= label[c] != kBackground;
        }
        if (!tissue) continue;
        // Face diagonals: Kuhn's q0-q2 unless it joins labels that never touch.
        int alternate[6];
        bool kuhn = pairs.touch(label[0], label[6]);
        for (int f = 0; f < 6; ++f) {
          const int* q = kFaceQuads[f];
          const bool kuhn_ok = pairs.touch(label[q[0]], label[q[2]]);
          const bool other_ok = pairs.touch(label[q[1]], label[q[3]]);
          alternate[f] = !kuhn_ok && other_ok;
          kuhn &= !alternate[f];
          if (!kuhn_ok && !other_ok) ++slab.conflicts;
        }
        auto emit = [&](std::array<std::int64_t, 4> t, const std::array<double, 3>* centre) {
          // Orientation from the lattice positions (exact small integers and halves).
          std::array<std::array<double, 3>, 4> p;
          for (int v = 0; v < 4; ++v) {
            if (t[v] < 0) {
              p[v] = *centre;
              continue;
            }
            const std::int64_t li = t[v] % lat[0], lj = t[v] / lat[0] % lat[1],
                               lk = t[v] / (lat[0] * lat[1]);
            p[v] = {pos(0, li), pos(1, lj), pos(2, lk)};
          }
          double a[3], b[3], c[3];
          for (int x = 0; x < 3; ++x) {
            a[x] = p[1][x] - p[0][x];
            b[x] = p[2][x] - p[0][x];
            c[x] = p[3][x] - p[0][x];
          }
          const double det = a[0] * (b[1] * c[2] - b[2] * c[1]) -
                             a[1] * (b[0] * c[2] - b[2] * c[0]) +
                             a[2] * (b[0] * c[1] - b[1] * c[0]);
          if (det < 0) std::swap(t[1], t[2]);
          slab.tets.push_back(t);
        };
        if (kuhn) {
          for (const auto& k : kKuhnTets) emit({id[k[0]], id[k[1]], id[k[2]], id[k[3]]}, nullptr);
          continue;
        }
        // The centre's label: one that touches every label of the cell, the most
        // frequent such (ties: the smallest); without one, the most frequent label.
        Label best = label[0];
        int best_count = -1;
        bool best_ok = false;
        for (int c = 0; c < 8; ++c) {
          int count = 0;
          bool ok = true;
          for (int d = 0; d < 8; ++d) {
            count += label[d] == label[c];
            ok &= pairs.touch(label[c], label[d]);
          }
          const bool better =
              (ok && !best_ok) ||
              (ok == best_ok && (count > best_count || (count == best_count && label[c] < best)));
          if (better) best = label[c], best_count = count, best_ok = ok;
        }
        if (!best_ok) ++slab.conflicts;
        std::array<double, 3> centre{};
        for (int c = 0; c < 8; ++c) {
          centre[0] += pos(0, ci + kCorner[c][0]) / 8;
          centre[1] += pos(1, cj + kCorner[c][1]) / 8;
          centre[2] += pos(2, ck + kCorner[c][2]) / 8;
        }
        const std::int64_t centre_id = -static_cast<std::int64_t>(slab.centres.size() + 1);
        slab.centres.push_back(centre);
        slab.centre_labels.push_back(best);
        ++slab.centre_cells;
        for (int f = 0; f < 6; ++f) {
          const int* q = kFaceQuads[f];
          const int s = alternate[f] ? 1 : 0;  // diagonal q[s] - q[s + 2]
          emit({id[q[s]], id[q[s + 1]], id[q[(s + 2) % 4]], centre_id}, &centre);
          emit({id[q[s]], id[q[(s + 2) % 4]], id[q[(s + 3) % 4]], centre_id}, &centre);
        }
      }
    }
  });

  // Number the used lattice points in lattice order, then the centres slab by slab.
  std::vector<Index> node_of(static_cast<std::size_t>(lattice_points), -1);
  for (const Slab& slab : slabs) {
    for (const auto& t : slab.tets) {
      for (std::int64_t v : t) {
        if (v >= 0) node_of[static_cast<std::size_t>(v)] = 0;
      }
    }
  }
  std::int64_t count = 0;
  for (auto& v : node_of) {
    if (v == 0) v = static_cast<Index>(std::min<std::int64_t>(count++, kMaxIndex));
  }
  std::int64_t centres = 0, tets = 0;
  for (const Slab& slab : slabs) {
    centres += static_cast<std::int64_t>(slab.centres.size());
    tets += static_cast<std::int64_t>(slab.tets.size());
  }
  if (count + centres > kMaxIndex) {
    return Status::error(ErrorCode::kTooLarge,
                         "marching background: nodes exceed the 32-bit index limit");
  }
  Background out;
  mesh::Mesh& m = out.tets;
  m.set_uniform(mesh::CellType::kTetrahedron);
  m.points.resize(static_cast<std::size_t>(3 * (count + centres)));
  out.node_labels.resize(static_cast<std::size_t>(count + centres));
  out.planes.assign(static_cast<std::size_t>(count + centres), 0);
  for (std::int64_t l = 0; l < lattice_points; ++l) {
    const Index v = node_of[static_cast<std::size_t>(l)];
    if (v < 0) continue;
    const std::int64_t li = l % lat[0], lj = l / lat[0] % lat[1], lk = l / (lat[0] * lat[1]);
    m.points[3 * static_cast<std::size_t>(v)] = pos(0, li);
    m.points[3 * static_cast<std::size_t>(v) + 1] = pos(1, lj);
    m.points[3 * static_cast<std::size_t>(v) + 2] = pos(2, lk);
    out.node_labels[static_cast<std::size_t>(v)] = voxel_label(li, lj, lk);
    std::uint8_t bits = 0;
    const std::int64_t ll[3] = {li, lj, lk};
    for (int a = 0; a < 3; ++a) {
      if (ll[a] == 0) bits |= std::uint8_t(1u << (2 * a));
      if (ll[a] == lat[a] - 1) bits |= std::uint8_t(2u << (2 * a));
    }
    out.planes[static_cast<std::size_t>(v)] = bits;
  }
  m.connectivity.reserve(static_cast<std::size_t>(4 * tets));
  std::int64_t base = count;
  for (const Slab& slab : slabs) {
    for (std::size_t c = 0; c < slab.centres.size(); ++c) {
      const std::size_t v = static_cast<std::size_t>(base) + c;
      for (int a = 0; a < 3; ++a) m.points[3 * v + a] = slab.centres[c][a];
      out.node_labels[v] = slab.centre_labels[c];
    }
    for (const auto& t : slab.tets) {
      for (std::int64_t v : t) {
        m.connectivity.push_back(v >= 0 ? node_of[static_cast<std::size_t>(v)]
                                        : static_cast<Index>(base + (-v - 1)));
      }
    }
    base += static_cast<std::int64_t>(slab.centres.size());
    out.centre_cells += slab.centre_cells;
    out.conflicts += slab.conflicts;
  }
  m.labels.assign(static_cast<std::size_t>(tets), 1);
  return out;
}

// The lattice background of the voxel path's splits (tet5, or graded): the cell image of
// dual_cells meshed as bricks or as a graded octree with the mixed cells kept fine.
Result<Background> lattice_background(const image::LabelImage& image,
                                      const MarchingMeshOptions& options, MarchingProduct& out) {
  auto unused = unused_label(image);
  if (!unused) return unused.status();
  const Label mixed = *unused;
  const image::LabelImage cells = dual_cells(image, mixed);
  auto grid = voxel::BrickGrid::create(cells, voxel::BrickOptions{});
  if (!grid) return grid.status();
  Background bg;
  mesh::Mesh& background = bg.tets;
  if (options.octree.graded()) {
    voxel::OctreeOptions octree = options.octree;
    octree.label_max_level[mixed] = 0;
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
  // Lattice point l of the cell image is voxel centre l - 1 (corner coordinate l - 1/2),
  // clamped onto the border planes; its label is that voxel's.
  const auto& n = image.size();
  const std::int64_t num_nodes = background.num_points();
  bg.node_labels.resize(static_cast<std::size_t>(num_nodes));
  bg.planes.assign(static_cast<std::size_t>(num_nodes), 0);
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
    bg.node_labels[static_cast<std::size_t>(v)] = image.at(voxel[0], voxel[1], voxel[2]);
    bg.planes[static_cast<std::size_t>(v)] = bits;
  });
  return bg;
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

  report_progress(progress, "background", 0.0);
  MarchingProduct out;
  const bool separating = !options.octree.graded() && options.element == voxel::ElementType::kTet6;
  auto built = separating ? separating_background(image) : lattice_background(image, options, out);
  if (!built) return built.status();
  mesh::Mesh background = std::move(built->tets);
  const std::vector<Label> node_labels = std::move(built->node_labels);
  const std::vector<std::uint8_t> planes = std::move(built->planes);
  out.centre_cells = built->centre_cells;
  out.separation_conflicts = built->conflicts;
  out.background_tets = background.num_cells();
  timer.lap("background");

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
  detail::to_physical(g, m.points);
  if (g.is_mirrored()) {
    for (std::int64_t c = 0; c < m.num_cells(); ++c)
      std::swap(m.cell_nodes(c)[1], m.cell_nodes(c)[2]);
  }
  timer.lap("coordinates");
  out.phase_seconds = timer.phases();
  return out;
}

}  // namespace voxmesh::pipeline
