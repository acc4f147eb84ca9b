// Point location in a volume mesh and the FE dipole source model.
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <memory>

#include "voxmesh/core/status.h"
#include "voxmesh/fem/analytic.h"
#include "voxmesh/fem/assembly.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::fem {

// Finds the cell containing a point: a uniform grid of cell bounding boxes, then the
// inverse map (element.h) of each candidate. Keeps a reference to the mesh.
class CellLocator {
 public:
  // kInvalidArgument for a mesh without supported 3-D cells.
  static Result<CellLocator> build(const mesh::Mesh& mesh);
  // The cell containing x (mm) and its reference coordinates; -1 when none does. Ties
  // (on shared faces) go to the lowest cell id.
  std::int64_t locate(const double x_mm[3], double xi[3]) const;

  CellLocator(CellLocator&&) noexcept;
  CellLocator& operator=(CellLocator&&) noexcept;
  ~CellLocator();

 private:
  struct Grid;
  explicit CellLocator(std::unique_ptr<Grid> grid);
  std::unique_ptr<Grid> grid_;
};

// Partial integration source model (Weinstein, Zhukov, Johnson 2000; Schimpf et al.
// 2002): -div(sigma grad u) = -div(p delta_x0) gives load_i = p . grad phi_i(x0) (SI:
// p in A m, grad in 1/m) on the nodes of the cell containing x0; sums to zero.
// kInvalidArgument when no cell contains the dipole.
Status add_dipole_partial_integration(const mesh::Mesh& mesh, const CellLocator& locator,
                                      const Dipole& dipole, const AssemblyOptions& options,
                                      Eigen::VectorXd& load);

}  // namespace voxmesh::fem
