#include "voxmesh/fem/assembly.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "huge_pages.h"
#include "voxmesh/fem/element.h"
#include "voxmesh/mesh/topology.h"

namespace voxmesh::fem {
namespace {

Status invalid(const std::string& m) { return Status::error(ErrorCode::kInvalidArgument, m); }

inline void atomic_min(std::atomic<std::int64_t>& a, std::int64_t v) {
  std::int64_t cur = a.load(std::memory_order_relaxed);
  while (v < cur && !a.compare_exchange_weak(cur, v, std::memory_order_relaxed)) {
  }
}

// Supported 3-D cells and node ids in range; kUnsupportedFormat names the first offender.
Status check_volume_mesh(const mesh::Mesh& mesh, const char* what) {
  if (mesh.num_cells() == 0) return invalid(std::string(what) + ": the mesh has no cells");
  if (!mesh.uniform_type && (mesh.cell_types.size() != mesh.labels.size() ||
                             mesh.offsets.size() != mesh.labels.size() + 1)) {
    return invalid(std::string(what) + ": inconsistent mixed-cell storage");
  }
  const std::int64_t np = mesh.num_points();
  const std::int64_t expected = mesh.uniform_type
                                    ? mesh.num_cells() * mesh::num_cell_nodes(*mesh.uniform_type)
                                    : mesh.offsets.back();
  if (static_cast<std::int64_t>(mesh.connectivity.size()) != expected) {
    return invalid(std::string(what) + ": connectivity size does not match the cells");
  }
  // A uniform mesh has one type to check.
  const std::int64_t typed = mesh.uniform_type ? 1 : mesh.num_cells();
  for (std::int64_t c = 0; c < typed; ++c) {
    const CellType t = mesh.cell_type(c);
    if (!mesh::is_known_cell_type(static_cast<int>(t)) || mesh::cell_dimension(t) != 3 ||
        !is_supported_element(t)) {
      return Status::error(
          ErrorCode::kUnsupportedFormat,
          std::string(what) + ": cell " + std::to_string(c) + " is a " +
              (mesh::is_known_cell_type(static_cast<int>(t)) ? mesh::cell_type_name(t)
                                                             : "cell of unknown type") +
              ", not a tetrahedron, hexahedron, wedge or pyramid");
    }
  }
  for (const Index id : mesh.connectivity) {
    if (id < 0 || id >= np) {
      return invalid(std::string(what) + ": node id " + std::to_string(id) + " out of range [0, " +
                     std::to_string(np) + ")");
    }
  }
  return Status::ok();
}

// Quadrature of one cell type with the reference values and gradients at each point.
struct ReferenceRule {
  CellType type{};
  int num_nodes = 0;
  std::vector<QuadraturePoint> points;
  std::vector<double> n;   // #points x num_nodes
  std::vector<double> dn;  // #points x num_nodes x 3
};

ReferenceRule make_rule(CellType type, int degree) {
  ReferenceRule r;
  r.type = type;
  r.num_nodes = mesh::num_cell_nodes(type);
  r.points = quadrature_rule(type, degree);
  r.n.resize(r.points.size() * r.num_nodes);
  r.dn.resize(r.points.size() * r.num_nodes * 3);
  for (std::size_t q = 0; q < r.points.size(); ++q) {
    double n[kMaxCellNodes], dn[kMaxCellNodes][3];
    shape_functions(type, r.points[q].xi, n, dn);
    for (int i = 0; i < r.num_nodes; ++i) {
      r.n[q * r.num_nodes + i] = n[i];
      for (int k = 0; k < 3; ++k) r.dn[(q * r.num_nodes + i) * 3 + k] = dn[i][k];
    }
  }
  return r;
}

// Rules by type slot: tetrahedra are affine (constant gradients): one point; the others
// at the requested degree.
struct RuleSet {
  ReferenceRule by_slot[mesh::kNumCellTypes];
  RuleSet(int degree, int tet_degree) {
    for (CellType t :
         {CellType::kTetrahedron, CellType::kHexahedron, CellType::kWedge, CellType::kPyramid}) {
      by_slot[mesh::cell_type_slot(t)] =
          make_rule(t, t == CellType::kTetrahedron ? tet_degree : degree);
    }
  }
  const ReferenceRule& operator[](CellType t) const { return by_slot[mesh::cell_type_slot(t)]; }
};

// J[r][c] = sum_i x_i[r] dn_i[c]; returns det J, inv = J^-1.
double jacobian_inverse(const double* coords, const double* dn, int nn, double inv[3][3]) {
  double j[3][3] = {{0, 0, 0}, {0, 0, 0}, {0, 0, 0}};
  for (int i = 0; i < nn; ++i)
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) j[r][c] += coords[3 * i + r] * dn[3 * i + c];
  const double c00 = j[1][1] * j[2][2] - j[1][2] * j[2][1];
  const double c01 = j[1][2] * j[2][0] - j[1][0] * j[2][2];
  const double c02 = j[1][0] * j[2][1] - j[1][1] * j[2][0];
  const double det = j[0][0] * c00 + j[0][1] * c01 + j[0][2] * c02;
  if (!(det > 0)) return det;
  inv[0][0] = c00 / det;
  inv[1][0] = c01 / det;
  inv[2][0] = c02 / det;
  inv[0][1] = (j[0][2] * j[2][1] - j[0][1] * j[2][2]) / det;
  inv[1][1] = (j[0][0] * j[2][2] - j[0][2] * j[2][0]) / det;
  inv[2][1] = (j[0][1] * j[2][0] - j[0][0] * j[2][1]) / det;
  inv[0][2] = (j[0][1] * j[1][2] - j[0][2] * j[1][1]) / det;
  inv[1][2] = (j[0][2] * j[1][0] - j[0][0] * j[1][2]) / det;
  inv[2][2] = (j[0][0] * j[1][1] - j[0][1] * j[1][0]) / det;
  return det;
}

void gather_coords(const mesh::Mesh& mesh, const Index* nodes, int nn, double* coords,
                   double* centroid) {
  centroid[0] = centroid[1] = centroid[2] = 0;
  for (int i = 0; i < nn; ++i) {
    const double* p = mesh.point(nodes[i]);
    for (int k = 0; k < 3; ++k) {
      coords[3 * i + k] = p[k];
      centroid[k] += p[k] / nn;
    }
  }
}

// ke (nn x nn, row-major) = sum_q w_q detJ_q G_q^T sigma G_q * scale; false (and the
// offending det in *bad_det) when det J <= 0 at a quadrature point.
bool element_stiffness(const ReferenceRule& rule, const double* coords, const double* sigma,
                       double scale, double* ke) {
  const int nn = rule.num_nodes;
  std::fill(ke, ke + nn * nn, 0.0);
  for (std::size_t q = 0; q < rule.points.size(); ++q) {
    const double* dn = &rule.dn[q * nn * 3];
    double inv[3][3];
    const double det = jacobian_inverse(coords, dn, nn, inv);
    if (!(det > 0)) return false;
    const double w = rule.points[q].weight * det * scale;
    double g[kMaxCellNodes][3], sg[kMaxCellNodes][3];
    for (int i = 0; i < nn; ++i) {
      for (int k = 0; k < 3; ++k) {
        g[i][k] = dn[3 * i] * inv[0][k] + dn[3 * i + 1] * inv[1][k] + dn[3 * i + 2] * inv[2][k];
      }
      for (int k = 0; k < 3; ++k) {
        sg[i][k] =
            w * (sigma[3 * k] * g[i][0] + sigma[3 * k + 1] * g[i][1] + sigma[3 * k + 2] * g[i][2]);
      }
    }
    for (int a = 0; a < nn; ++a)
      for (int b = a; b < nn; ++b) {
        ke[a * nn + b] += g[a][0] * sg[b][0] + g[a][1] * sg[b][1] + g[a][2] * sg[b][2];
      }
  }
  for (int a = 0; a < nn; ++a)
    for (int b = 0; b < a; ++b) ke[a * nn + b] = ke[b * nn + a];
  return true;
}

// Insertion sort: rows hold ~27 (hexahedra) to ~15 (tetrahedra) entries.
void sort_small(Index* v, std::int64_t n) {
  for (std::int64_t i = 1; i < n; ++i) {
    const Index x = v[i];
    std::int64_t j = i;
    for (; j > 0 && v[j - 1] > x; --j) v[j] = v[j - 1];
    v[j] = x;
  }
}

// The symmetric sparsity pattern of K (row i: every node sharing a cell with i, sorted),
// written straight into k's compressed storage. One pass over the rows in blocks: each
// block's rows go to a buffer of its own (the column ids, freed after the copy), then the
// prefix sum places them.
Status build_pattern(const mesh::Mesh& mesh, const mesh::NodeCells& inc, SparseMatrix& k) {
  const std::int64_t np = mesh.num_points();
  constexpr std::int64_t kRows = 1 << 16;
  const std::int64_t num_blocks = (np + kRows - 1) / kRows;
  std::vector<std::vector<Index>> columns(num_blocks);
  std::vector<std::int64_t> counts(np + 1, 0);
  // Per-thread "last row that saw this node" markers: dedupe without a search.
  tbb::enumerable_thread_specific<std::vector<Index>> markers;
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, num_blocks, 1), [&](const auto& blocks) {
    std::vector<Index>& mark = markers.local();
    if (mark.empty()) mark.assign(np, -1);
    for (std::int64_t blk = blocks.begin(); blk != blocks.end(); ++blk) {
      std::vector<Index>& cols = columns[blk];
      const std::int64_t r1 = std::min(np, (blk + 1) * kRows);
      cols.reserve(static_cast<std::size_t>(r1 - blk * kRows) * 28);  // a hex row: 27
      for (std::int64_t i = blk * kRows; i < r1; ++i) {
        const std::size_t first = cols.size();
        for (std::int64_t e = inc.start[i]; e < inc.start[i + 1]; ++e) {
          const Index c = inc.cells[e];
          const Index* nodes = mesh.cell_nodes(c);
          const int nn = mesh.cell_size(c);
          for (int a = 0; a < nn; ++a) {
            if (mark[nodes[a]] != static_cast<Index>(i)) {
              mark[nodes[a]] = static_cast<Index>(i);
              cols.push_back(nodes[a]);
            }
          }
        }
        // Isolated nodes (in no cell) keep a diagonal entry: K stays square and the
        // solver can refuse them by name.
        if (cols.size() == first) cols.push_back(static_cast<Index>(i));
        sort_small(cols.data() + first, static_cast<std::int64_t>(cols.size() - first));
        counts[i + 1] = static_cast<std::int64_t>(cols.size() - first);
      }
    }
  });
  for (std::int64_t i = 0; i < np; ++i) counts[i + 1] += counts[i];
  const std::int64_t nnz = counts[np];
  if (nnz > std::numeric_limits<SparseMatrix::StorageIndex>::max()) {
    return Status::error(ErrorCode::kTooLarge, "assembly: " + std::to_string(nnz) +
                                                   " matrix entries exceed the 32-bit index limit");
  }
  markers.clear();
  k.resize(np, np);
  k.makeCompressed();
  k.resizeNonZeros(nnz);
  auto* outer = k.outerIndexPtr();
  auto* inner = k.innerIndexPtr();
  detail::advise_huge_pages(inner, sizeof(*inner) * nnz);
  detail::advise_huge_pages(k.valuePtr(), sizeof(double) * nnz);
  for (std::int64_t i = 0; i <= np; ++i) {
    outer[i] = static_cast<SparseMatrix::StorageIndex>(counts[i]);
  }
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, num_blocks, 1), [&](const auto& blocks) {
    for (std::int64_t blk = blocks.begin(); blk != blocks.end(); ++blk) {
      std::copy(columns[blk].begin(), columns[blk].end(), inner + counts[blk * kRows]);
      std::vector<Index>().swap(columns[blk]);
    }
  });
  double* values = k.valuePtr();
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nnz, 1 << 16),
                    [&](const auto& r) { std::fill(values + r.begin(), values + r.end(), 0.0); });
  return Status::ok();
}

// Dense per-label lookup (labels are 16-bit): no map search per cell.
struct LabelTable {
  std::vector<LabelConductivity> values;
  explicit LabelTable(const ConductivityModel& m) : values(std::size_t{kMaxLabel} + 1) {
    for (const auto& [label, c] : m.by_label) values[label] = c;
  }
};

void tensor_of(const LabelConductivity& c, const std::array<double, 3>& centre,
               const double* centroid, double* s) {
  for (int i = 0; i < 9; ++i) s[i] = 0;
  if (c.radial == c.tangential) {
    s[0] = s[4] = s[8] = c.radial;
    return;
  }
  double r[3] = {centroid[0] - centre[0], centroid[1] - centre[1], centroid[2] - centre[2]};
  const double len = std::sqrt(r[0] * r[0] + r[1] * r[1] + r[2] * r[2]);
  if (!(len > 0)) {
    // No radial direction at the centre: the isotropic value of equal volume
    // (sigma_r sigma_t^2)^(1/3).
    s[0] = s[4] = s[8] = std::cbrt(c.radial * c.tangential * c.tangential);
    return;
  }
  for (double& v : r) v /= len;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) {
      s[3 * i + j] = (c.radial - c.tangential) * r[i] * r[j] + (i == j ? c.tangential : 0);
    }
}

// Face quadrature on the reference triangle (Dunavant's 7-point rule, degree 5; weights
// sum to 1/2) and the 3x3 Gauss square (degree 5; weights sum to 4).
struct FacePoint {
  double u, v, w;
};
const std::vector<FacePoint>& triangle_points() {
  static const std::vector<FacePoint> pts = [] {
    const double a1 = 0.059715871789770, b1 = 0.470142064105115;
    const double a2 = 0.797426985353087, b2 = 0.101286507323456;
    const double w0 = 0.225 / 2, w1 = 0.132394152788506 / 2, w2 = 0.125939180544827 / 2;
    return std::vector<FacePoint>{{1.0 / 3, 1.0 / 3, w0}, {a1, b1, w1}, {b1, a1, w1}, {b1, b1, w1},
                                  {a2, b2, w2},           {b2, a2, w2}, {b2, b2, w2}};
  }();
  return pts;
}
const std::vector<FacePoint>& square_points() {
  static const std::vector<FacePoint> pts = [] {
    const double g[3] = {-std::sqrt(0.6), 0, std::sqrt(0.6)};
    const double w[3] = {5.0 / 9, 8.0 / 9, 5.0 / 9};
    std::vector<FacePoint> p;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j) p.push_back({g[i], g[j], w[i] * w[j]});
    return p;
  }();
  return pts;
}

}  // namespace

std::array<double, 9> ConductivityModel::tensor(Label label, const double centroid_mm[3]) const {
  std::array<double, 9> s{};
  const auto it = by_label.find(label);
  if (it == by_label.end()) return s;
  tensor_of(it->second, centre_mm, centroid_mm, s.data());
  return s;
}

Status ConductivityModel::validate_for(const mesh::Mesh& mesh) const {
  for (const auto& [label, c] : by_label) {
    if (!std::isfinite(c.radial) || c.radial <= 0 || !std::isfinite(c.tangential) ||
        c.tangential <= 0) {
      return invalid("conductivity of label " + std::to_string(label) +
                     " must be finite and > 0 S/m");
    }
  }
  for (double v : centre_mm) {
    if (!std::isfinite(v)) return invalid("conductivity model: the centre must be finite");
  }
  std::vector<char> seen(std::size_t{kMaxLabel} + 1, 0);
  for (const Label l : mesh.labels) seen[l] = 1;
  for (std::size_t l = 0; l < seen.size(); ++l) {
    if (seen[l] && !by_label.count(static_cast<Label>(l))) {
      return invalid("conductivity model: no conductivity for label " + std::to_string(l));
    }
  }
  return Status::ok();
}

Status AssemblyOptions::validate() const {
  if (!std::isfinite(length_unit_m) || length_unit_m <= 0) {
    return invalid("assembly: length_unit_m must be finite and > 0");
  }
  if (degree < 1 || degree > 18) return invalid("assembly: degree must be in 1..18");
  return Status::ok();
}

Result<SparseMatrix> assemble_stiffness(const mesh::Mesh& mesh, const ConductivityModel& sigma,
                                        const AssemblyOptions& options) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  VOXMESH_RETURN_IF_ERROR(check_volume_mesh(mesh, "assembly"));
  VOXMESH_RETURN_IF_ERROR(sigma.validate_for(mesh));
  if (mesh.num_points() > std::numeric_limits<SparseMatrix::StorageIndex>::max()) {
    return Status::error(ErrorCode::kTooLarge, "assembly: too many points");
  }

  SparseMatrix k;
  const mesh::NodeCells inc = mesh::node_cells(mesh);
  VOXMESH_RETURN_IF_ERROR(build_pattern(mesh, inc, k));
  const RuleSet rules(options.degree, 1);
  const LabelTable table(sigma);
  const double scale = options.length_unit_m;  // (1/L)^2 from the gradients, L^3 from dV
  const auto* outer = k.outerIndexPtr();
  const auto* inner = k.innerIndexPtr();
  double* values = k.valuePtr();
  std::atomic<std::int64_t> bad_cell{std::numeric_limits<std::int64_t>::max()};

  // Deterministic and lock-free: cells go in chunks; a chunk's element matrices are formed
  // in parallel into one buffer (kChunk x 64 doubles, 134 MB: never all cells' blocks at
  // once), then scattered in parallel over the rows, each row taking its cells' rows in
  // ascending cell order. So K has the same bits for every thread count and run, and the
  // peak stays the matrix plus the node-cell incidence plus the buffer.
  constexpr std::int64_t kChunk = std::int64_t{1} << 18;
  constexpr int kBlock = kMaxCellNodes * kMaxCellNodes;
  const std::int64_t num_cells = mesh.num_cells();
  std::vector<double> blocks(static_cast<std::size_t>(std::min(kChunk, num_cells)) * kBlock);
  std::vector<std::int64_t> cursor(inc.start.begin(), inc.start.end() - 1);
  for (std::int64_t c0 = 0; c0 < num_cells; c0 += kChunk) {
    const std::int64_t c1 = std::min(num_cells, c0 + kChunk);
    tbb::parallel_for(tbb::blocked_range<std::int64_t>(c0, c1, 1024), [&](const auto& range) {
      // Voxel meshes are mostly translated copies of one cell with one tensor: a cell whose
      // shape (coordinates relative to its first node), type and tensor equal those of the
      // previous cell reuses its matrix (bit-identical, so determinism is kept).
      double coords[3 * kMaxCellNodes], centroid[3], s[9];
      double last_shape[3 * kMaxCellNodes], last_s[9];
      CellType last_type{};
      const double* last_block = nullptr;
      for (std::int64_t c = range.begin(); c != range.end(); ++c) {
        const CellType t = mesh.cell_type(c);
        const ReferenceRule& rule = rules[t];
        const int nn = rule.num_nodes;
        gather_coords(mesh, mesh.cell_nodes(c), nn, coords, centroid);
        tensor_of(table.values[mesh.labels[c]], sigma.centre_mm, centroid, s);
        double shape[3 * kMaxCellNodes];
        for (int i = 0; i < 3 * nn; ++i) shape[i] = coords[i] - coords[i % 3];
        double* block = &blocks[(c - c0) * kBlock];
        if (last_block && t == last_type && std::equal(shape, shape + 3 * nn, last_shape) &&
            std::equal(s, s + 9, last_s)) {
          std::copy(last_block, last_block + nn * nn, block);
          continue;
        }
        // The matrix depends on the shape only: computing it from `shape` makes reuse exact.
        if (!element_stiffness(rule, shape, s, scale, block)) {
          atomic_min(bad_cell, c);
          last_block = nullptr;
          continue;
        }
        std::copy(shape, shape + 3 * nn, last_shape);
        std::copy(s, s + 9, last_s);
        last_type = t;
        last_block = block;
      }
    });
    if (bad_cell.load() != std::numeric_limits<std::int64_t>::max()) break;
    // The node ids this chunk touches (a narrow band for voxel meshes).
    Index lo = std::numeric_limits<Index>::max(), hi = -1;
    for (auto p = mesh.cell_begin(c0);
         p < (c1 == num_cells ? static_cast<std::int64_t>(mesh.connectivity.size())
                              : mesh.cell_begin(c1));
         ++p) {
      lo = std::min(lo, mesh.connectivity[p]);
      hi = std::max(hi, mesh.connectivity[p]);
    }
    tbb::parallel_for(tbb::blocked_range<Index>(lo, hi + 1, 2048), [&](const auto& range) {
      for (Index i = range.begin(); i != range.end(); ++i) {
        std::int64_t e = cursor[i];
        const auto* row = inner + outer[i];
        const auto* end = inner + outer[i + 1];
        for (; e < inc.start[i + 1] && inc.cells[e] < c1; ++e) {
          const Index c = inc.cells[e];
          const Index* nodes = mesh.cell_nodes(c);
          const int nn = mesh.cell_size(c);
          int a = 0;
          while (a < nn && nodes[a] != i) ++a;
          const double* ke = &blocks[(c - c0) * kBlock + a * nn];
          for (int b = 0; b < nn; ++b) {
            values[std::lower_bound(row, end, nodes[b]) - inner] += ke[b];
          }
        }
        cursor[i] = e;
      }
    });
  }
  const std::int64_t bad = bad_cell.load();
  if (bad != std::numeric_limits<std::int64_t>::max()) {
    return Status::error(ErrorCode::kQualityFailure,
                         "assembly: cell " + std::to_string(bad) + " (" +
                             mesh::cell_type_name(mesh.cell_type(bad)) +
                             ") has det J <= 0 at a quadrature point (inverted or degenerate)");
  }
  return k;
}

Status add_face_flux(const mesh::Mesh& mesh, const std::vector<mesh::CellFace>& faces,
                     const std::function<double(const double* x_mm)>& g,
                     const AssemblyOptions& options, Eigen::VectorXd& load) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  if (load.size() != mesh.num_points()) {
    return invalid("face flux: load has " + std::to_string(load.size()) + " rows, the mesh " +
                   std::to_string(mesh.num_points()) + " points");
  }
  if (!g) return invalid("face flux: no flux function");
  const double area_scale = options.length_unit_m * options.length_unit_m;
  for (const mesh::CellFace& f : faces) {
    if (f.cell < 0 || f.cell >= mesh.num_cells()) {
      return invalid("face flux: cell " + std::to_string(f.cell) + " out of range");
    }
    const CellType t = mesh.cell_type(f.cell);
    if (!mesh::is_known_cell_type(static_cast<int>(t)) || mesh::cell_dimension(t) != 3) {
      return Status::error(ErrorCode::kUnsupportedFormat,
                           "face flux: cell " + std::to_string(f.cell) + " is not a volume cell");
    }
    const mesh::CellTypeInfo& info = mesh::cell_info(t);
    if (f.local < 0 || f.local >= info.num_faces) {
      return invalid("face flux: cell " + std::to_string(f.cell) + " has no local face " +
                     std::to_string(f.local));
    }
    const mesh::LocalFace& lf = info.faces[f.local];
    const Index* nodes = mesh.cell_nodes(f.cell);
    Index ids[4];
    const double* p[4];
    for (int i = 0; i < lf.size; ++i) {
      ids[i] = nodes[lf.nodes[i]];
      if (ids[i] < 0 || ids[i] >= mesh.num_points()) return invalid("face flux: node out of range");
      p[i] = mesh.point(ids[i]);
    }
    // The restriction of every supported element's functions to a face is the face's own
    // P1 (triangle) or Q1 (quadrilateral) function, Bedrosian's pyramid included.
    if (lf.size == 3) {
      double e1[3], e2[3];
      for (int k = 0; k < 3; ++k) {
        e1[k] = p[1][k] - p[0][k];
        e2[k] = p[2][k] - p[0][k];
      }
      const double nx = e1[1] * e2[2] - e1[2] * e2[1], ny = e1[2] * e2[0] - e1[0] * e2[2],
                   nz = e1[0] * e2[1] - e1[1] * e2[0];
      const double jac = std::sqrt(nx * nx + ny * ny + nz * nz);
      for (const FacePoint& q : triangle_points()) {
        const double phi[3] = {1 - q.u - q.v, q.u, q.v};
        double x[3];
        for (int k = 0; k < 3; ++k) x[k] = phi[0] * p[0][k] + phi[1] * p[1][k] + phi[2] * p[2][k];
        const double w = q.w * jac * area_scale * g(x);
        for (int i = 0; i < 3; ++i) load[ids[i]] += w * phi[i];
      }
    } else {
      for (const FacePoint& q : square_points()) {
        const double u = q.u, v = q.v;
        const double phi[4] = {0.25 * (1 - u) * (1 - v), 0.25 * (1 + u) * (1 - v),
                               0.25 * (1 + u) * (1 + v), 0.25 * (1 - u) * (1 + v)};
        const double du[4] = {-0.25 * (1 - v), 0.25 * (1 - v), 0.25 * (1 + v), -0.25 * (1 + v)};
        const double dv[4] = {-0.25 * (1 - u), -0.25 * (1 + u), 0.25 * (1 + u), 0.25 * (1 - u)};
        double x[3] = {0, 0, 0}, xu[3] = {0, 0, 0}, xv[3] = {0, 0, 0};
        for (int i = 0; i < 4; ++i)
          for (int k = 0; k < 3; ++k) {
            x[k] += phi[i] * p[i][k];
            xu[k] += du[i] * p[i][k];
            xv[k] += dv[i] * p[i][k];
          }
        const double nx = xu[1] * xv[2] - xu[2] * xv[1], ny = xu[2] * xv[0] - xu[0] * xv[2],
                     nz = xu[0] * xv[1] - xu[1] * xv[0];
        const double w = q.w * std::sqrt(nx * nx + ny * ny + nz * nz) * area_scale * g(x);
        for (int i = 0; i < 4; ++i) load[ids[i]] += w * phi[i];
      }
    }
  }
  return Status::ok();
}

Status add_volume_source(const mesh::Mesh& mesh, const std::function<double(const double* x_mm)>& f,
                         const AssemblyOptions& options, Eigen::VectorXd& load) {
  VOXMESH_RETURN_IF_ERROR(options.validate());
  VOXMESH_RETURN_IF_ERROR(check_volume_mesh(mesh, "volume source"));
  if (load.size() != mesh.num_points()) {
    return invalid("volume source: load has " + std::to_string(load.size()) + " rows, the mesh " +
                   std::to_string(mesh.num_points()) + " points");
  }
  if (!f) return invalid("volume source: no source function");
  // One degree above the stiffness rule, tets included: f is only sampled.
  const RuleSet rules(options.degree + 1, options.degree + 1);
  const double vol_scale = options.length_unit_m * options.length_unit_m * options.length_unit_m;
  std::atomic<std::int64_t> bad_cell{std::numeric_limits<std::int64_t>::max()};
  // Sequential over cells: f is a user callback that need not be thread-safe.
  double coords[3 * kMaxCellNodes], centroid[3];
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    const ReferenceRule& rule = rules[mesh.cell_type(c)];
    const int nn = rule.num_nodes;
    const Index* nodes = mesh.cell_nodes(c);
    gather_coords(mesh, nodes, nn, coords, centroid);
    for (std::size_t q = 0; q < rule.points.size(); ++q) {
      double inv[3][3];
      const double det = jacobian_inverse(coords, &rule.dn[q * nn * 3], nn, inv);
      if (!(det > 0)) {
        atomic_min(bad_cell, c);
        break;
      }
      const double* n = &rule.n[q * nn];
      double x[3] = {0, 0, 0};
      for (int i = 0; i < nn; ++i)
        for (int k = 0; k < 3; ++k) x[k] += n[i] * coords[3 * i + k];
      const double w = rule.points[q].weight * det * vol_scale * f(x);
      for (int i = 0; i < nn; ++i) load[nodes[i]] += w * n[i];
    }
  }
  if (bad_cell.load() != std::numeric_limits<std::int64_t>::max()) {
    return Status::error(ErrorCode::kQualityFailure, "volume source: cell " +
                                                         std::to_string(bad_cell.load()) +
                                                         " has det J <= 0 at a quadrature point");
  }
  return Status::ok();
}

}  // namespace voxmesh::fem
