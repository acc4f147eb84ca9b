#include "voxmesh/validate/conformity.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <numeric>

#include "voxmesh/mesh/topology.h"

namespace voxmesh::validate {

namespace {

using P3 = std::array<double, 3>;

P3 pt(const mesh::Mesh& m, Index i) { return {m.point(i)[0], m.point(i)[1], m.point(i)[2]}; }
P3 sub(const P3& a, const P3& b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
P3 cross(const P3& a, const P3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}
double dot(const P3& a, const P3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
double orient(const P3& a, const P3& b, const P3& c, const P3& d) {
  return dot(sub(b, a), cross(sub(c, a), sub(d, a)));
}

// q strictly inside tet (a,b,c,d) (either orientation), up to a relative tolerance.
bool in_tet(const P3& q, const P3& a, const P3& b, const P3& c, const P3& d) {
  const double v = orient(a, b, c, d);
  if (v == 0) return false;
  const double tol = -1e-12 * std::abs(v);
  const double s = v > 0 ? 1 : -1;
  return s * orient(q, b, c, d) > tol && s * orient(a, q, c, d) > tol &&
         s * orient(a, b, q, d) > tol && s * orient(a, b, c, q) > tol;
}

bool in_cell(const mesh::Mesh& m, std::int64_t c, const P3& q) {
  const mesh::CellTypeInfo& info = mesh::cell_info(m.cell_type(c));
  if (info.dimension != 3) return false;
  const Index* v = m.cell_nodes(c);
  for (int t = 0; t < info.num_tets; ++t) {
    const int* k = info.tets[t];
    if (in_tet(q, pt(m, v[k[0]]), pt(m, v[k[1]]), pt(m, v[k[2]]), pt(m, v[k[3]]))) return true;
  }
  return false;
}

// A point just outside the face, off its centroid (weights avoid landing exactly on a
// neighbour's split diagonal).
P3 probe_point(const mesh::Mesh& m, const std::array<Index, 4>& f) {
  const int n = f[3] < 0 ? 3 : 4;
  static constexpr double kW3[3] = {0.41, 0.33, 0.26};
  static constexpr double kW4[4] = {0.31, 0.27, 0.23, 0.19};
  P3 c{0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const P3 p = pt(m, f[i]);
    for (int d = 0; d < 3; ++d) c[d] += (n == 3 ? kW3[i] : kW4[i]) * p[d];
  }
  // Outward normal (Newell) and a step of 1e-3 of the face size.
  P3 nrm{0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const P3 a = pt(m, f[i]), b = pt(m, f[(i + 1) % n]);
    nrm[0] += (a[1] - b[1]) * (a[2] + b[2]);
    nrm[1] += (a[2] - b[2]) * (a[0] + b[0]);
    nrm[2] += (a[0] - b[0]) * (a[1] + b[1]);
  }
  const double len = std::sqrt(dot(nrm, nrm));
  if (len == 0) return c;
  const double step = 1e-3 * std::sqrt(0.5 * len);
  for (int d = 0; d < 3; ++d) c[d] += step * nrm[d] / len;
  return c;
}

}  // namespace

std::vector<std::string> ConformityReport::problems() const {
  std::vector<std::string> p;
  auto add = [&](std::int64_t n, const char* what) {
    if (n) p.push_back(std::to_string(n) + " " + what);
  };
  add(invalid_node_ids, "connectivity entries refer to no node");
  add(degenerate_cells, "cells repeat a node");
  add(overshared_faces, "faces are shared by more than two cells");
  add(misoriented_faces, "shared faces have the same orientation in both cells");
  add(boundary_faces_inside,
      "boundary faces lie inside the mesh (hanging node or mismatched split)");
  add(unused_nodes, "nodes are used by no cell");
  add(duplicate_nodes, "nodes duplicate another node's coordinates");
  add(nonfinite_nodes, "nodes have a NaN or infinite coordinate");
  return p;
}

namespace {

// The cells holding a face shared by 3+ cells, and those holding a face two cells give the
// same orientation. Only run when the face table counted such faces, so a plain sort of
// every face record is fine.
void face_problem_cells(const mesh::Mesh& mesh, std::vector<std::int64_t>& overshared,
                        std::vector<std::int64_t>& misoriented) {
  struct Record {
    std::array<Index, 4> key;  // sorted nodes, -1 padded
    bool forward;              // the outward winding runs from the smallest node to the
                               // smaller of its two neighbours
    Index cell;
  };
  std::vector<Record> recs;
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    const mesh::CellTypeInfo& info = mesh::cell_info(mesh.cell_type(c));
    const Index* v = mesh.cell_nodes(c);
    for (int f = 0; f < info.num_faces; ++f) {
      const mesh::LocalFace& lf = info.faces[f];
      std::array<Index, 4> nodes{-1, -1, -1, -1};
      for (int i = 0; i < lf.size; ++i) nodes[i] = v[lf.nodes[i]];
      int lo = 0;
      for (int i = 1; i < lf.size; ++i) lo = nodes[i] < nodes[lo] ? i : lo;
      const bool forward = nodes[(lo + 1) % lf.size] < nodes[(lo + lf.size - 1) % lf.size];
      std::array<Index, 4> key = nodes;
      // Insertion sort of 3 or 4 ids (std::sort on a 4-array trips GCC 12's bounds check).
      for (int i = 1; i < lf.size; ++i) {
        for (int j = i; j > 0 && key[j] < key[j - 1]; --j) std::swap(key[j], key[j - 1]);
      }
      recs.push_back({key, forward, static_cast<Index>(c)});
    }
  }
  std::sort(recs.begin(), recs.end(),
            [](const Record& a, const Record& b) { return a.key < b.key; });
  for (std::size_t i = 0; i < recs.size();) {
    std::size_t j = i + 1;
    while (j < recs.size() && recs[j].key == recs[i].key) ++j;
    if (j - i > 2) {
      for (std::size_t k = i; k < j; ++k) overshared.push_back(recs[k].cell);
    } else if (j - i == 2 && recs[i].forward == recs[i + 1].forward) {
      misoriented.push_back(recs[i].cell);
      misoriented.push_back(recs[i + 1].cell);
    }
    i = j;
  }
}

void add_finding(ConformityReport& r, const mesh::Mesh& mesh, const char* key, std::int64_t count,
                 const char* what, bool cells, std::vector<std::int64_t> ids) {
  if (count == 0) return;
  r.findings.push_back({key, std::to_string(count) + " " + what, count, cells,
                        first_offenders(mesh, std::move(ids), cells)});
}

}  // namespace

ConformityReport check_conformity(const mesh::Mesh& mesh) {
  constexpr std::size_t kMaxFirst = kMaxOffenders;
  ConformityReport r;
  const std::int64_t np = mesh.num_points();
  std::vector<char> used(static_cast<std::size_t>(np), 0);
  std::vector<std::int64_t> invalid_cells, degenerate_cells, unused, nonfinite, duplicates;
  std::vector<std::int64_t> overshared_cells, misoriented_cells, inside_cells;
  for (std::int64_t c = 0; c < mesh.num_cells(); ++c) {
    const Index* v = mesh.cell_nodes(c);
    const int n = mesh.cell_size(c);
    bool bad = false;
    for (int i = 0; i < n; ++i) {
      if (v[i] < 0 || v[i] >= np) {
        ++r.invalid_node_ids;
        bad = true;
      } else {
        used[v[i]] = 1;
      }
    }
    if (bad && invalid_cells.size() < kMaxFirst) invalid_cells.push_back(c);
    for (int i = 0; i < n && !bad; ++i)
      for (int j = i + 1; j < n; ++j)
        if (v[i] == v[j]) {
          ++r.degenerate_cells;
          if (degenerate_cells.size() < kMaxFirst) degenerate_cells.push_back(c);
          i = n;
          break;
        }
  }
  // Every finding so far, in problems() order; the geometric ones are added below.
  auto finish = [&]() -> ConformityReport& {
    add_finding(r, mesh, "invalid_node_ids", r.invalid_node_ids,
                "connectivity entries refer to no node", true, invalid_cells);
    add_finding(r, mesh, "degenerate_cells", r.degenerate_cells, "cells repeat a node", true,
                degenerate_cells);
    add_finding(r, mesh, "overshared_faces", r.overshared_faces,
                "faces are shared by more than two cells", true, overshared_cells);
    add_finding(r, mesh, "misoriented_faces", r.misoriented_faces,
                "shared faces have the same orientation in both cells", true, misoriented_cells);
    add_finding(r, mesh, "boundary_faces_inside", r.boundary_faces_inside,
                "boundary faces lie inside the mesh (hanging node or mismatched split)", true,
                inside_cells);
    add_finding(r, mesh, "unused_nodes", r.unused_nodes, "nodes are used by no cell", false,
                unused);
    add_finding(r, mesh, "duplicate_nodes", r.duplicate_nodes,
                "nodes duplicate another node's coordinates", false, duplicates);
    add_finding(r, mesh, "nonfinite_nodes", r.nonfinite_nodes,
                "nodes have a NaN or infinite coordinate", false, nonfinite);
    return r;
  };
  // Invalid ids make faces and geometry meaningless: stop here.
  if (r.invalid_node_ids) return finish();
  for (std::int64_t p = 0; p < np; ++p) {
    if (!used[p]) {
      ++r.unused_nodes;
      if (unused.size() < kMaxFirst) unused.push_back(p);
    }
    const double* x = mesh.point(p);
    if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(x[2])) {
      ++r.nonfinite_nodes;
      if (nonfinite.size() < kMaxFirst) nonfinite.push_back(p);
    }
  }
  // NaN breaks the ordering the duplicate search sorts by, and every face test.
  if (r.nonfinite_nodes) return finish();

  // Duplicate coordinates: sort node ids by position.
  std::vector<Index> order(static_cast<std::size_t>(np));
  std::iota(order.begin(), order.end(), Index{0});
  auto lexless = [&](Index a, Index b) {
    const double *pa = mesh.point(a), *pb = mesh.point(b);
    return std::lexicographical_compare(pa, pa + 3, pb, pb + 3);
  };
  tbb::parallel_sort(order.begin(), order.end(), lexless);
  for (std::size_t i = 1; i < order.size(); ++i) {
    const double *pa = mesh.point(order[i - 1]), *pb = mesh.point(order[i]);
    if (pa[0] == pb[0] && pa[1] == pb[1] && pa[2] == pb[2]) {
      ++r.duplicate_nodes;
      duplicates.push_back(order[i - 1]);
      duplicates.push_back(order[i]);
    }
  }
  order = {};

  const mesh::NodeCells inc = mesh::node_cells(mesh);
  const mesh::FaceTable table = mesh::build_faces(mesh, inc, mesh::FaceSelection::kBoundary);
  r.faces = table.num_faces;
  r.misoriented_faces = table.misoriented;
  r.overshared_faces = table.overshared;
  r.boundary_faces = table.num_boundary;
  if (r.misoriented_faces || r.overshared_faces) {
    face_problem_cells(mesh, overshared_cells, misoriented_cells);
  }

  // A boundary face with mesh just outside it is not a real boundary.
  const std::vector<mesh::Face>& boundary = table.faces;
  std::vector<char> inside(boundary.size(), 0);
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, boundary.size(), 1024),
                    [&](const auto& range) {
                      for (std::size_t b = range.begin(); b != range.end(); ++b) {
                        const std::array<Index, 4> f = mesh::face_nodes(mesh, boundary[b]);
                        const P3 q = probe_point(mesh, f);
                        for (int i = 0; i < 4 && !inside[b]; ++i) {
                          if (f[i] < 0) continue;
                          for (const Index* k = inc.begin(f[i]); k != inc.end(f[i]); ++k) {
                            if (*k != boundary[b].cell[0] && in_cell(mesh, *k, q)) {
                              inside[b] = 1;
                              break;
                            }
                          }
                        }
                      }
                    });
  for (std::size_t b = 0; b < boundary.size(); ++b) {
    if (!inside[b]) continue;
    ++r.boundary_faces_inside;
    inside_cells.push_back(boundary[b].cell[0]);
  }
  return finish();
}

}  // namespace voxmesh::validate
