// Assembly of -div(sigma grad u) = f on a volume mesh: per-element conductivity tensors
// by label, the global stiffness matrix (Eigen sparse, symmetric, both triangles), and
// load vectors for boundary fluxes. SI throughout: coordinates in mm are scaled by
// AssemblyOptions::length_unit_m, so K is in S and loads in A.
#pragma once

#include <Eigen/Core>
#include <Eigen/SparseCore>
#include <array>
#include <functional>
#include <map>
#include <vector>

#include "voxmesh/core/status.h"
#include "voxmesh/mesh/mesh.h"
#include "voxmesh/mesh/sets.h"

namespace voxmesh::fem {

// Row-major (Eigen's CG multiplies a RowMajor matrix in parallel under OpenMP) with 32-bit
// indices, what Eigen's IncompleteCholesky factors: up to 2^31 entries (~80 M hexahedral
// nodes); beyond, assembly fails with kTooLarge. A thin subclass only to give it a move
// constructor: Eigen 3.4's SparseMatrix has none, so a matrix returned through Result<>
// would be copied two or three times (2.6 GB each for the 1 mm phantom). Use it as the
// Eigen matrix it is (SparseMatrix::Base where an Eigen template needs the exact type).
class SparseMatrix : public Eigen::SparseMatrix<double, Eigen::RowMajor, int> {
 public:
  using Base = Eigen::SparseMatrix<double, Eigen::RowMajor, int>;
  SparseMatrix() = default;
  SparseMatrix(Eigen::Index rows, Eigen::Index cols) : Base(rows, cols) {}
  SparseMatrix(const SparseMatrix&) = default;
  SparseMatrix(SparseMatrix&& other) noexcept { Base::swap(other); }
  SparseMatrix& operator=(const SparseMatrix&) = default;
  SparseMatrix& operator=(SparseMatrix&& other) noexcept {
    Base::swap(other);
    return *this;
  }
  ~SparseMatrix() = default;
  // From any Eigen sparse expression (k.transpose(), a - b, ...).
  template <class Other>
  SparseMatrix(const Eigen::SparseMatrixBase<Other>& other) : Base(other) {}  // NOLINT
  template <class Other>
  SparseMatrix& operator=(const Eigen::SparseMatrixBase<Other>& other) {
    Base::operator=(other);
    return *this;
  }
};

// sigma = radial r r^T + tangential (I - r r^T), r the unit direction from `centre_mm` to
// the element centroid (equal values: isotropic, no direction needed).
struct LabelConductivity {
  double radial = 1;      // S/m
  double tangential = 1;  // S/m
};

struct ConductivityModel {
  std::map<Label, LabelConductivity> by_label;
  std::array<double, 3> centre_mm{0, 0, 0};
  // The tensor of a cell with label `label` and centroid `centroid_mm` (row-major 3x3).
  // The label must be present (validate_for).
  std::array<double, 9> tensor(Label label, const double centroid_mm[3]) const;
  // kInvalidArgument when a label of `mesh` has no entry or a value is not finite and > 0.
  Status validate_for(const mesh::Mesh& mesh) const;
};

struct AssemblyOptions {
  double length_unit_m = 1e-3;  // metres per mesh coordinate unit
  // Quadrature degree for non-affine cells (hexahedra, wedges, pyramids): 2 = 2x2x2 Gauss,
  // 1..18. Tetrahedra always take one point (constant gradients). Loads use degree + 1.
  int degree = 2;
  Status validate() const;
};

// K_ij = sum_e int_e grad phi_i . sigma_e grad phi_j dV, sigma_e the tensor at the cell's
// centroid. Multi-threaded (TBB) and deterministic: the same bits for every thread count
// (cells in chunks; each row sums its cells' contributions in cell order). Peak memory: K
// (12 bytes per entry, ~27 entries per hexahedral node) + the node-cell incidence + a
// 134 MB block buffer; 1 mm phantom (8 M hexahedra): 3.0 GB, 16-20 s on 2 cores.
// kUnsupportedFormat for a cell type element.h does not support (or 2-D cells),
// kInvalidArgument for a bad conductivity model, kQualityFailure for an element with
// det J <= 0 at a quadrature point (naming the cell).
Result<SparseMatrix> assemble_stiffness(const mesh::Mesh& mesh, const ConductivityModel& sigma,
                                        const AssemblyOptions& options = {});

// Neumann data: load_i += int_F g phi_i dS over the given faces (outward from their
// cell), g(x_mm) the outward current density sigma du/dn in A/m^2. load has #points rows.
Status add_face_flux(const mesh::Mesh& mesh, const std::vector<mesh::CellFace>& faces,
                     const std::function<double(const double* x_mm)>& g,
                     const AssemblyOptions& options, Eigen::VectorXd& load);

// Source term: load_i += int f phi_i dV, f(x_mm) in A/m^3. Sequential (f need not be
// thread-safe).
Status add_volume_source(const mesh::Mesh& mesh, const std::function<double(const double* x_mm)>& f,
                         const AssemblyOptions& options, Eigen::VectorXd& load);

}  // namespace voxmesh::fem
