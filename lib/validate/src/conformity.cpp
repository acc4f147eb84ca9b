#include "voxmesh/validate/conformity.h"

#include <tbb/parallel_for.h>
#include <tbb/parallel_sort.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace voxmesh::validate {

namespace {

constexpr Index kPad = std::numeric_limits<Index>::max();

struct FaceRecord {
  std::array<Index, 4> key;  // sorted node ids, triangles padded with kPad
  std::int64_t cell;
  std::int8_t local;  // local face number
  std::int8_t sign;   // orientation class: opposite orientations differ
};

bool key_less(const FaceRecord& a, const FaceRecord& b) {
  if (a.key != b.key) return a.key < b.key;
  return a.cell < b.cell || (a.cell == b.cell && a.local < b.local);
}

// Orientation class of a cyclic node sequence: rotate the smallest id to the front and
// compare its two neighbours; reversing the cycle flips the result.
std::int8_t cycle_sign(const Index* f, int n) {
  int m = 0;
  for (int i = 1; i < n; ++i)
    if (f[i] < f[m]) m = i;
  return f[(m + 1) % n] < f[(m + n - 1) % n] ? 1 : -1;
}

std::vector<FaceRecord> collect_faces(const mesh::Mesh& mesh) {
  // Face counts per cell prefix-summed so records fill in parallel, deterministically.
  const std::int64_t nc = mesh.num_cells();
  std::vector<std::int64_t> start(static_cast<std::size_t>(nc) + 1, 0);
  for (std::int64_t c = 0; c < nc; ++c)
    start[c + 1] = start[c] + mesh::cell_faces(mesh.cell_type(c)).count;
  std::vector<FaceRecord> faces(static_cast<std::size_t>(start.back()));
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, nc, 1 << 14), [&](const auto& r) {
    for (std::int64_t c = r.begin(); c != r.end(); ++c) {
      const Index* v = mesh.cell_nodes(c);
      const auto& cf = mesh::cell_faces(mesh.cell_type(c));
      for (int f = 0; f < cf.count; ++f) {
        FaceRecord& rec = faces[start[c] + f];
        const int n = cf.nodes[f][3] < 0 ? 3 : 4;
        Index fn[4] = {kPad, kPad, kPad, kPad};
        for (int i = 0; i < n; ++i) fn[i] = v[cf.nodes[f][i]];
        rec.sign = cycle_sign(fn, n);
        std::sort(fn, fn + n);
        rec.key = {fn[0], fn[1], fn[2], fn[3]};
        rec.cell = c;
        rec.local = static_cast<std::int8_t>(f);
      }
    }
  });
  tbb::parallel_sort(faces.begin(), faces.end(), key_less);
  return faces;
}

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
  const mesh::CellTets& tets = mesh::cell_tets(m.cell_type(c));
  const Index* v = m.cell_nodes(c);
  for (int t = 0; t < tets.count; ++t) {
    const int* k = tets.nodes[t];
    if (in_tet(q, pt(m, v[k[0]]), pt(m, v[k[1]]), pt(m, v[k[2]]), pt(m, v[k[3]]))) return true;
  }
  return false;
}

// Node -> incident cells (CSR).
struct Incidence {
  std::vector<std::int64_t> start;
  std::vector<std::int64_t> cells;
};

Incidence node_cells(const mesh::Mesh& m) {
  Incidence inc;
  inc.start.assign(static_cast<std::size_t>(m.num_points()) + 1, 0);
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const Index* v = m.cell_nodes(c);
    for (int i = 0; i < m.cell_size(c); ++i) ++inc.start[v[i] + 1];
  }
  std::partial_sum(inc.start.begin(), inc.start.end(), inc.start.begin());
  inc.cells.resize(static_cast<std::size_t>(inc.start.back()));
  std::vector<std::int64_t> fill(inc.start.begin(), inc.start.end() - 1);
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    const Index* v = m.cell_nodes(c);
    for (int i = 0; i < m.cell_size(c); ++i) inc.cells[fill[v[i]]++] = c;
  }
  return inc;
}

BoundaryFace make_boundary_face(const mesh::Mesh& m, const FaceRecord& r) {
  BoundaryFace bf;
  const auto& cf = mesh::cell_faces(m.cell_type(r.cell));
  const Index* v = m.cell_nodes(r.cell);
  for (int i = 0; i < 4; ++i) bf.nodes[i] = cf.nodes[r.local][i] < 0 ? -1 : v[cf.nodes[r.local][i]];
  bf.cell = r.cell;
  return bf;
}

// A point just outside the face, off its centroid (weights avoid landing exactly on a
// neighbour's split diagonal).
P3 probe_point(const mesh::Mesh& m, const BoundaryFace& f) {
  const int n = f.nodes[3] < 0 ? 3 : 4;
  static constexpr double kW3[3] = {0.41, 0.33, 0.26};
  static constexpr double kW4[4] = {0.31, 0.27, 0.23, 0.19};
  P3 c{0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const P3 p = pt(m, f.nodes[i]);
    for (int d = 0; d < 3; ++d) c[d] += (n == 3 ? kW3[i] : kW4[i]) * p[d];
  }
  // Outward normal (Newell) and a step of 1e-3 of the face size.
  P3 nrm{0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const P3 a = pt(m, f.nodes[i]), b = pt(m, f.nodes[(i + 1) % n]);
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
  return p;
}

namespace {

// Every distinct face once: the faces owned by one cell (outward) and the counts of
// shared faces that break conformity.
struct FaceScan {
  std::vector<BoundaryFace> boundary;  // in face-key order
  std::int64_t faces = 0;
  std::int64_t misoriented = 0;
  std::int64_t overshared = 0;
};

FaceScan scan_faces(const mesh::Mesh& mesh) {
  const auto faces = collect_faces(mesh);
  FaceScan scan;
  for (std::size_t s = 0; s < faces.size();) {
    std::size_t e = s + 1;
    while (e < faces.size() && faces[e].key == faces[s].key) ++e;
    ++scan.faces;
    if (e - s == 1) {
      scan.boundary.push_back(make_boundary_face(mesh, faces[s]));
    } else if (e - s == 2) {
      scan.misoriented += faces[s].sign == faces[s + 1].sign;
    } else {
      ++scan.overshared;
    }
    s = e;
  }
  return scan;
}

}  // namespace

std::vector<BoundaryFace> boundary_faces(const mesh::Mesh& mesh) {
  std::vector<BoundaryFace> out = scan_faces(mesh).boundary;
  std::sort(out.begin(), out.end(), [](const BoundaryFace& a, const BoundaryFace& b) {
    return a.cell < b.cell || (a.cell == b.cell && a.nodes < b.nodes);
  });
  return out;
}

ConformityReport check_conformity(const mesh::Mesh& mesh) {
  ConformityReport r;
  const std::int64_t np = mesh.num_points();
  std::vector<char> used(static_cast<std::size_t>(np), 0);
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
    for (int i = 0; i < n && !bad; ++i)
      for (int j = i + 1; j < n; ++j)
        if (v[i] == v[j]) {
          ++r.degenerate_cells;
          i = n;
          break;
        }
  }
  // Invalid ids make faces and geometry meaningless: stop here.
  if (r.invalid_node_ids) return r;
  for (char u : used) r.unused_nodes += !u;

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
    r.duplicate_nodes += pa[0] == pb[0] && pa[1] == pb[1] && pa[2] == pb[2];
  }

  FaceScan scan = scan_faces(mesh);
  r.faces = scan.faces;
  r.misoriented_faces = scan.misoriented;
  r.overshared_faces = scan.overshared;
  const std::vector<BoundaryFace>& boundary = scan.boundary;
  r.boundary_faces = static_cast<std::int64_t>(boundary.size());

  // A boundary face with mesh just outside it is not a real boundary.
  const Incidence inc = node_cells(mesh);
  std::vector<char> inside(boundary.size(), 0);
  tbb::parallel_for(
      tbb::blocked_range<std::size_t>(0, boundary.size(), 1024), [&](const auto& range) {
        for (std::size_t b = range.begin(); b != range.end(); ++b) {
          const BoundaryFace& f = boundary[b];
          const P3 q = probe_point(mesh, f);
          for (int i = 0; i < 4 && !inside[b]; ++i) {
            if (f.nodes[i] < 0) continue;
            for (std::int64_t k = inc.start[f.nodes[i]]; k < inc.start[f.nodes[i] + 1]; ++k) {
              const std::int64_t c = inc.cells[k];
              if (c != f.cell && in_cell(mesh, c, q)) {
                inside[b] = 1;
                break;
              }
            }
          }
        }
      });
  for (char i : inside) r.boundary_faces_inside += i;
  return r;
}

}  // namespace voxmesh::validate
