#include "voxmesh/voxel/graded_mesher.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <numeric>

#include "split_tables.h"

namespace voxmesh::voxel {

const char* graded_element_name(GradedElement e) {
  switch (e) {
    case GradedElement::kTet5:
      return "tet5";
    case GradedElement::kTet6:
      return "tet6";
    case GradedElement::kHybrid:
      return "hybrid";
  }
  return "?";
}

namespace {

// Points in doubled lattice coordinates (2 x brick-lattice index), so that centres and
// midpoints of cells above level 0 are integers too; every node is a lattice point (even).
using Point = std::array<std::int64_t, 3>;

enum FaceKind : std::uint8_t { kPlainFace, kFanFace, kCoarseFace };

// Face f of a cube: axis f / 2, low side (f even) or high side; in-face axes u, v.
struct FaceFrame {
  int axis, side, u, v;
};
constexpr FaceFrame face_frame(int f) { return {f / 2, f % 2, (f / 2 + 1) % 3, (f / 2 + 2) % 3}; }
// Face corners in cyclic order as (u, v) offsets.
constexpr int kFaceCorner[4][2] = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};

struct CellState {
  std::uint8_t kind[6] = {};
  std::uint8_t mid_mask[6] = {};  // kFanFace: edge midpoints m0..m3 that exist
  std::uint8_t split_mask = 0;    // faces whose centre is a corner of a finer cell
  bool transition = false;
};

class Lattice {
 public:
  Lattice(const BrickGrid& grid, std::vector<Index>& ids)
      : lx_(grid.lattice_size(0)), ly_(grid.lattice_size(1)), ids_(ids) {}
  std::int64_t index(std::int64_t i, std::int64_t j, std::int64_t k) const {
    return i + lx_ * (j + ly_ * k);
  }
  // Doubled coordinates, even on every axis.
  Index& at(const Point& d) {
    return ids_[static_cast<std::size_t>(index(d[0] / 2, d[1] / 2, d[2] / 2))];
  }
  Index at(const Point& d) const {
    return ids_[static_cast<std::size_t>(index(d[0] / 2, d[1] / 2, d[2] / 2))];
  }

 private:
  std::int64_t lx_, ly_;
  std::vector<Index>& ids_;
};

Point corner_point(const OctreeCell& c, int corner) {
  const std::int64_t s = 2 * c.size();
  return {2 * std::int64_t{c.i} + s * kHexCorner[corner][0],
          2 * std::int64_t{c.j} + s * kHexCorner[corner][1],
          2 * std::int64_t{c.k} + s * kHexCorner[corner][2]};
}

Point centre_point(const OctreeCell& c) {
  const std::int64_t h = c.size();
  return {2 * std::int64_t{c.i} + h, 2 * std::int64_t{c.j} + h, 2 * std::int64_t{c.k} + h};
}

// Point on face f at in-face offsets (cu, cv) in half-cell units (0, 1, 2).
Point face_point(const OctreeCell& c, int f, int cu, int cv) {
  const FaceFrame fr = face_frame(f);
  const std::int64_t h = c.size();  // half a cell edge in doubled units
  Point p{2 * std::int64_t{c.i}, 2 * std::int64_t{c.j}, 2 * std::int64_t{c.k}};
  p[fr.axis] += 2 * h * fr.side;
  p[fr.u] += h * cu;
  p[fr.v] += h * cv;
  return p;
}

Point face_corner(const OctreeCell& c, int f, int q) {
  return face_point(c, f, 2 * kFaceCorner[q][0], 2 * kFaceCorner[q][1]);
}

// Midpoint of face edge q (between corners q and q + 1).
Point face_midpoint(const OctreeCell& c, int f, int q) {
  const int a = q, b = (q + 1) % 4;
  return face_point(c, f, kFaceCorner[a][0] + kFaceCorner[b][0],
                    kFaceCorner[a][1] + kFaceCorner[b][1]);
}

CellState classify(const OctreeCell& c, const CellOctree& tree, const Lattice& lattice) {
  CellState st;
  const std::int64_t s = c.size();
  for (int f = 0; f < 6; ++f) {
    const FaceFrame fr = face_frame(f);
    if (c.level > 0) {
      for (int q = 0; q < 4; ++q)
        if (lattice.at(face_midpoint(c, f, q)) >= 0) st.mid_mask[f] |= 1 << q;
      if (lattice.at(face_point(c, f, 1, 1)) >= 0) st.split_mask |= 1 << f;
      if (st.mid_mask[f] || (st.split_mask & (1 << f))) {
        st.kind[f] = kFanFace;
        continue;
      }
    }
    std::int64_t b[3] = {c.i, c.j, c.k};
    b[fr.axis] += fr.side ? s : -1;
    if (tree.level_at(b[0], b[1], b[2]) == c.level + 1) st.kind[f] = kCoarseFace;
  }
  // Plain faces follow the same rule as coarse faces (tets: the diagonal through the
  // odd-odd corner; hybrid: the quad, which the coarse side's split face keeps as a
  // quarter quad), so only fan faces need the cone.
  for (int f = 0; f < 6; ++f) st.transition |= st.kind[f] == kFanFace;
  return st;
}

// Fan faces: with 1 or 2 hanging midpoints and no centre node the face is fanned from a
// midpoint (3 or 4 triangles); otherwise from the face centre (4 + midpoints).
bool fans_from_centre(const CellState& st, int f) {
  return (st.split_mask & (1 << f)) || __builtin_popcount(st.mid_mask[f]) > 2;
}
int fan_triangles(const CellState& st, int f) {
  const int mids = __builtin_popcount(st.mid_mask[f]);
  return fans_from_centre(st, f) ? 4 + mids : 2 + mids;
}
// Hybrid split faces: quarters whose two midpoints exist stay quads (pyramids; the finer
// cell across has that quad as its face); the rest of the face is fanned from the centre.
int full_quarters(int mask) {
  int n = 0;
  for (int q = 0; q < 4; ++q) n += ((mask >> q) & 1) && ((mask >> ((q + 3) % 4)) & 1);
  return n;
}

struct Counts {
  std::int64_t cells = 0, conn = 0;
};

Counts count_cells(const CellState& st, GradedElement element) {
  if (!st.transition) {
    switch (element) {
      case GradedElement::kTet5:
        return {5, 20};
      case GradedElement::kTet6:
        return {6, 24};
      case GradedElement::kHybrid:
        return {1, 8};
    }
  }
  Counts n;
  for (int f = 0; f < 6; ++f) {
    if (st.kind[f] == kFanFace && element == GradedElement::kHybrid && (st.split_mask & (1 << f))) {
      const int pyramids = full_quarters(st.mid_mask[f]);
      const int tets = fan_triangles(st, f) - 2 * pyramids;
      n.cells += pyramids + tets;
      n.conn += 5 * pyramids + 4 * tets;
    } else if (st.kind[f] == kFanFace) {
      const int tets = fan_triangles(st, f);
      n.cells += tets;
      n.conn += 4 * tets;
    } else if (element == GradedElement::kHybrid) {
      n.cells += 1;
      n.conn += 5;
    } else {
      n.cells += 2;
      n.conn += 8;
    }
  }
  return n;
}

std::int64_t det3(const Point& a, const Point& b, const Point& c, const Point& o) {
  const std::int64_t x[3] = {a[0] - o[0], a[1] - o[1], a[2] - o[2]};
  const std::int64_t y[3] = {b[0] - o[0], b[1] - o[1], b[2] - o[2]};
  const std::int64_t z[3] = {c[0] - o[0], c[1] - o[1], c[2] - o[2]};
  return x[0] * (y[1] * z[2] - y[2] * z[1]) - x[1] * (y[0] * z[2] - y[2] * z[0]) +
         x[2] * (y[0] * z[1] - y[1] * z[0]);
}

// The corner of face corners pc[0..3] (doubled coordinates, cell edge s2) whose in-face
// coordinates are odd multiples of the cell edge. On a quarter of a coarser cell's face
// it is that face's centre; a Kuhn split along the cell's odd-corner diagonal puts every
// face diagonal through it (see kuhn_odd_corner).
int odd_face_corner(const Point pc[4], int f, std::int64_t s2) {
  const FaceFrame fr = face_frame(f);
  for (int q = 0; q < 4; ++q)
    if (((pc[q][fr.u] / s2) & 1) && ((pc[q][fr.v] / s2) & 1)) return q;
  return 0;  // unreachable: one corner of an aligned square is odd-odd
}

// Writes the cells of one leaf.
struct Emitter {
  const Lattice& lattice;
  GradedElement element;
  bool mirrored;
  const detail::SplitTables& tables;
  Index* conn;
  Label* labels;
  mesh::CellType* types;  // hybrid only
  std::int64_t* offsets;  // hybrid only: offset of each written cell
  std::int64_t conn_pos;  // hybrid only: connectivity position of conn

  void put(mesh::CellType t, std::initializer_list<Index> nodes, Label label) {
    if (types) {
      *types++ = t;
      *offsets++ = conn_pos;
      conn_pos += static_cast<std::int64_t>(nodes.size());
    }
    for (Index n : nodes) *conn++ = n;
    *labels++ = label;
  }

  // Tet (apex, p, q, r), oriented positive in index space (negative when mirrored).
  void tet(const Point& apex, Index apex_id, const Point& p, const Point& q, const Point& r,
           Label label) {
    const std::int64_t d = det3(p, q, r, apex);
    const bool flip = (d < 0) != mirrored;
    if (flip) {
      put(mesh::CellType::kTetrahedron, {apex_id, lattice.at(q), lattice.at(p), lattice.at(r)},
          label);
    } else {
      put(mesh::CellType::kTetrahedron, {apex_id, lattice.at(p), lattice.at(q), lattice.at(r)},
          label);
    }
  }

  // A face with one or two hanging midpoints and no centre node (face-local rule, the
  // same from both sides; q counts in the face's own frame):
  //   one, on edge q:          (m_q v_q+1 v_q+2) (m_q v_q+2 v_q+3) (m_q v_q+3 v_q)
  //   two opposite, q, q + 2:  (m_q v_q+1 v_q+2) (m_q v_q+2 m_q+2) (m_q m_q+2 v_q+3)
  //                            (m_q v_q+3 v_q), q the lower of the two
  //   two adjacent, q, q + 1:  (m_q v_q+1 m_q+1) (m_q m_q+1 v_q+3) (m_q+1 v_q+2 v_q+3)
  //                            (m_q v_q+3 v_q), v_q+1 their shared corner
  // Coned from the cell centre these give dihedral angles in [30, 125.3] degrees.
  void emit_midpoint_fan(const OctreeCell& c, int f, int mask, const Point pc[4], const Point& cp,
                         Index centre_id) {
    auto v = [&](int q) { return pc[q % 4]; };
    auto m = [&](int q) { return face_midpoint(c, f, q % 4); };
    const Label l = c.label;
    if (__builtin_popcount(mask) == 1) {
      const int q = __builtin_ctz(mask);
      tet(cp, centre_id, m(q), v(q + 1), v(q + 2), l);
      tet(cp, centre_id, m(q), v(q + 2), v(q + 3), l);
      tet(cp, centre_id, m(q), v(q + 3), v(q), l);
      return;
    }
    if (mask == 0b0101 || mask == 0b1010) {
      const int q = mask == 0b0101 ? 0 : 1;
      tet(cp, centre_id, m(q), v(q + 1), v(q + 2), l);
      tet(cp, centre_id, m(q), v(q + 2), m(q + 2), l);
      tet(cp, centre_id, m(q), m(q + 2), v(q + 3), l);
      tet(cp, centre_id, m(q), v(q + 3), v(q), l);
      return;
    }
    int q = 0;  // adjacent pair q, q + 1
    while (!((mask >> q) & 1) || !((mask >> ((q + 1) % 4)) & 1)) ++q;
    tet(cp, centre_id, m(q), v(q + 1), m(q + 1), l);
    tet(cp, centre_id, m(q), m(q + 1), v(q + 3), l);
    tet(cp, centre_id, m(q + 1), v(q + 2), v(q + 3), l);
    tet(cp, centre_id, m(q), v(q + 3), v(q), l);
  }

  // Pyramid from the apex over quad (a b c d) in cyclic order, based so that
  // (p1 - p0) x (p2 - p0) points at the apex (VTK), reversed for mirrored frames.
  void pyramid(const Point& apex, Index apex_id, const Point quad[4], Label label) {
    const bool towards = det3(quad[1], quad[2], apex, quad[0]) > 0;
    const bool reverse = towards == mirrored;
    const int order[4] = {0, reverse ? 3 : 1, 2, reverse ? 1 : 3};
    put(mesh::CellType::kPyramid,
        {lattice.at(quad[order[0]]), lattice.at(quad[order[1]]), lattice.at(quad[order[2]]),
         lattice.at(quad[order[3]]), apex_id},
        label);
  }

  // Hybrid split face: quarter q (corner v_q, midpoints m_q-1 and m_q, centre F) is a
  // pyramid when both midpoints exist; the ring edges of the other quarters are fanned
  // from F (the mesh boundary there: no cell across).
  void emit_split_quads(const OctreeCell& c, int f, int mask, const Point pc[4], const Point& cp,
                        Index centre_id) {
    const Point fc = face_point(c, f, 1, 1);
    for (int q = 0; q < 4; ++q) {
      const int prev = (q + 3) % 4;
      const bool full = ((mask >> q) & 1) && ((mask >> prev) & 1);
      if (full) {
        const Point quad[4] = {pc[q], face_midpoint(c, f, q), fc, face_midpoint(c, f, prev)};
        pyramid(cp, centre_id, quad, c.label);
        continue;
      }
      // Ring edges of quarter q: (m_prev or v_prev .. v_q) when m_prev is missing it is
      // the edge v_prev v_q, shared with quarter prev: emit it from the quarter whose
      // corner comes first, i.e. here only the edge after v_q when m_q is missing, and the
      // half edges touching v_q that exist.
      if ((mask >> prev) & 1) tet(cp, centre_id, face_midpoint(c, f, prev), pc[q], fc, c.label);
      if ((mask >> q) & 1) {
        tet(cp, centre_id, pc[q], face_midpoint(c, f, q), fc, c.label);
      } else {
        tet(cp, centre_id, pc[q], pc[(q + 1) % 4], fc, c.label);
      }
    }
  }

  void emit(const OctreeCell& c, const CellState& st, Index centre_id) {
    Index v[8];
    for (int k = 0; k < 8; ++k) v[k] = lattice.at(corner_point(c, k));
    if (!st.transition) {
      switch (element) {
        case GradedElement::kHybrid: {
          const auto& order = tables.hex_by_class[detail::kDefaultHexClass];
          put(mesh::CellType::kHexahedron,
              {v[order[0]], v[order[1]], v[order[2]], v[order[3]], v[order[4]], v[order[5]],
               v[order[6]], v[order[7]]},
              c.label);
          return;
        }
        case GradedElement::kTet5: {
          // The split whose face diagonals join the corners of EVEN parity on the cell's
          // scale (the mirror of the isotropic tet5's convention): a face next to a
          // coarser cell lies on an even plane, where that diagonal runs through the
          // coarse face's centre, so coarse faces need no transition.
          const std::int64_t s = c.size();
          const auto& split =
              ((c.i / s + c.j / s + c.k / s) & 1) ? tables.tet5_even : tables.tet5_odd;
          for (const auto& t : split)
            put(mesh::CellType::kTetrahedron, {v[t[0]], v[t[1]], v[t[2]], v[t[3]]}, c.label);
          return;
        }
        case GradedElement::kTet6: {
          // Kuhn split around the diagonal from the odd corner o (every coordinate an odd
          // multiple of the cell edge) to its antipode: the six paths o -> o' along the
          // axes. Each face's diagonal then runs through o or o', i.e. through the face's
          // odd-odd corner, the rule every tet6 face follows (plain or coarse).
          const std::int64_t s = c.size();
          const int o[3] = {((c.i / s) & 1) ? 0 : 1, ((c.j / s) & 1) ? 0 : 1,
                            ((c.k / s) & 1) ? 0 : 1};
          static constexpr int kOrders[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2},
                                                {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
          const Point origin = corner_point(c, 0);
          const std::int64_t s2 = 2 * s;
          for (const auto& order : kOrders) {
            Point path[4];
            int at[3] = {o[0], o[1], o[2]};
            for (int step = 0; step < 4; ++step) {
              if (step > 0) at[order[step - 1]] ^= 1;
              path[step] = {origin[0] + s2 * at[0], origin[1] + s2 * at[1], origin[2] + s2 * at[2]};
            }
            tet(path[0], lattice.at(path[0]), path[1], path[2], path[3], c.label);
          }
          return;
        }
      }
    }
    const Point cp = centre_point(c);
    for (int f = 0; f < 6; ++f) {
      Point pc[4];
      for (int q = 0; q < 4; ++q) pc[q] = face_corner(c, f, q);
      switch (st.kind[f]) {
        case kFanFace: {
          if (element == GradedElement::kHybrid && (st.split_mask & (1 << f))) {
            emit_split_quads(c, f, st.mid_mask[f], pc, cp, centre_id);
            break;
          }
          if (fans_from_centre(st, f)) {
            const Point fc = face_point(c, f, 1, 1);
            Point ring[8];
            int n = 0;
            for (int q = 0; q < 4; ++q) {
              ring[n++] = pc[q];
              if (st.mid_mask[f] & (1 << q)) ring[n++] = face_midpoint(c, f, q);
            }
            for (int r = 0; r < n; ++r) tet(cp, centre_id, ring[r], ring[(r + 1) % n], fc, c.label);
            break;
          }
          emit_midpoint_fan(c, f, st.mid_mask[f], pc, cp, centre_id);
          break;
        }
        default: {
          const std::int64_t s2 = 2 * c.size();
          int q = odd_face_corner(pc, f, s2);  // the diagonal's first corner
          // Tets: coarse faces and tet6 take the diagonal through the odd-odd corner, tet5
          // the one joining the corners of even parity on the cell's scale (the same on
          // coarse faces, which lie on even planes).
          if (element == GradedElement::kTet5 && st.kind[f] != kCoarseFace) {
            const std::int64_t parity = (pc[0][0] / s2 + pc[0][1] / s2 + pc[0][2] / s2) & 1;
            q = parity ? 1 : 0;
          }
          if (element == GradedElement::kHybrid) {  // plain or coarse: the quad
            pyramid(cp, centre_id, pc, c.label);
            break;
          }
          tet(cp, centre_id, pc[q], pc[(q + 1) % 4], pc[(q + 2) % 4], c.label);
          tet(cp, centre_id, pc[q], pc[(q + 2) % 4], pc[(q + 3) % 4], c.label);
          break;
        }
      }
    }
  }
};

}  // namespace

Result<GradedMesh> emit_graded_elements(const BrickGrid& grid, const CellOctree& tree,
                                        GradedElement element) {
  const auto& cells = tree.cells();
  const std::int64_t lx = grid.lattice_size(0), ly = grid.lattice_size(1),
                     lz = grid.lattice_size(2);
  const std::int64_t num_leaves = static_cast<std::int64_t>(cells.size());
  GradedMesh out;
  std::vector<Index>& ids = out.nodes.lattice.node_of_lattice;
  ids.assign(static_cast<std::size_t>(lx * ly * lz), -1);
  Lattice lattice(grid, ids);

  // 1. Cell corners are nodes.
  for (const OctreeCell& c : cells)
    for (int k = 0; k < 8; ++k) lattice.at(corner_point(c, k)) = 0;

  // 2. Classify every cell against the corner marks (read only).
  std::vector<CellState> states(cells.size());
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, num_leaves, 4096), [&](const auto& r) {
    for (std::int64_t c = r.begin(); c != r.end(); ++c)
      states[static_cast<std::size_t>(c)] =
          classify(cells[static_cast<std::size_t>(c)], tree, lattice);
  });

  // 3. Centres of transition cells above level 0 and of fan faces are lattice nodes too.
  for (std::int64_t c = 0; c < num_leaves; ++c) {
    const OctreeCell& cell = cells[static_cast<std::size_t>(c)];
    const CellState& st = states[static_cast<std::size_t>(c)];
    if (!st.transition) continue;
    lattice.at(centre_point(cell)) = 0;
    for (int f = 0; f < 6; ++f)
      if (st.kind[f] == kFanFace && fans_from_centre(st, f))
        lattice.at(face_point(cell, f, 1, 1)) = 0;
  }

  // 4. Number in slice order (plane by plane, rows, x fastest). Every node is a lattice
  //    point: level-0 cells have no hanging nodes, so they are never transition cells.
  std::vector<std::int64_t> per_plane(static_cast<std::size_t>(lz) + 1, 0);
  tbb::parallel_for(std::int64_t{0}, lz, [&](std::int64_t k) {
    const Index* plane = ids.data() + k * lx * ly;
    per_plane[static_cast<std::size_t>(k) + 1] =
        std::count_if(plane, plane + lx * ly, [](Index i) { return i >= 0; });
  });
  std::partial_sum(per_plane.begin(), per_plane.end(), per_plane.begin());
  auto fits = checked_index(per_plane.back(), "number of mesh nodes");
  if (!fits) return fits.status();
  std::vector<double>& pos = out.nodes.lattice.positions;
  pos.resize(static_cast<std::size_t>(per_plane.back()) * 3);
  tbb::parallel_for(std::int64_t{0}, lz, [&](std::int64_t k) {
    std::int64_t id = per_plane[static_cast<std::size_t>(k)];
    Index* plane = ids.data() + k * lx * ly;
    for (std::int64_t j = 0; j < ly; ++j) {
      for (std::int64_t i = 0; i < lx; ++i) {
        Index& slot = plane[i + lx * j];
        if (slot < 0) continue;
        slot = static_cast<Index>(id);
        pos[3 * id] = grid.corner_coordinate(0, i);
        pos[3 * id + 1] = grid.corner_coordinate(1, j);
        pos[3 * id + 2] = grid.corner_coordinate(2, k);
        ++id;
      }
    }
  });
  std::vector<Index> centre_of(cells.size(), -1);
  for (std::int64_t c = 0; c < num_leaves; ++c) {
    if (states[static_cast<std::size_t>(c)].transition)
      centre_of[static_cast<std::size_t>(c)] =
          lattice.at(centre_point(cells[static_cast<std::size_t>(c)]));
  }

  // 5. Centre nodes to recentre after shifting: transition-cell centres and the centres of
  //    fan faces that no finer cell has as a corner (each such face once: sorted, unique).
  for (std::int64_t c = 0; c < num_leaves; ++c) {
    const OctreeCell& cell = cells[static_cast<std::size_t>(c)];
    const CellState& st = states[static_cast<std::size_t>(c)];
    if (!st.transition) continue;
    GradedNodes::Centre centre;
    centre.node = centre_of[static_cast<std::size_t>(c)];
    for (int k = 0; k < 8; ++k) centre.corners[k] = lattice.at(corner_point(cell, k));
    out.nodes.centres.push_back(centre);
    for (int f = 0; f < 6; ++f) {
      if (st.kind[f] != kFanFace || (st.split_mask & (1 << f)) || !fans_from_centre(st, f))
        continue;
      GradedNodes::Centre face;
      face.node = lattice.at(face_point(cell, f, 1, 1));
      face.corners.fill(-1);
      for (int q = 0; q < 4; ++q) face.corners[q] = lattice.at(face_corner(cell, f, q));
      out.nodes.centres.push_back(face);
    }
  }
  std::sort(out.nodes.centres.begin(), out.nodes.centres.end(),
            [](const auto& a, const auto& b) { return a.node < b.node; });
  out.nodes.centres.erase(
      std::unique(out.nodes.centres.begin(), out.nodes.centres.end(),
                  [](const auto& a, const auto& b) { return a.node == b.node; }),
      out.nodes.centres.end());

  // 6. Cells, prefix-summed per leaf so chunks fill their own ranges in parallel.
  std::vector<std::int64_t> first_cell(cells.size() + 1, 0), first_conn(cells.size() + 1, 0);
  for (std::int64_t c = 0; c < num_leaves; ++c) {
    const Counts n = count_cells(states[static_cast<std::size_t>(c)], element);
    first_cell[static_cast<std::size_t>(c) + 1] = first_cell[static_cast<std::size_t>(c)] + n.cells;
    first_conn[static_cast<std::size_t>(c) + 1] = first_conn[static_cast<std::size_t>(c)] + n.conn;
  }
  auto cells_ok = checked_index(first_cell.back(), "number of elements");
  if (!cells_ok) return cells_ok.status();
  mesh::Mesh& m = out.mesh;
  const bool hybrid = element == GradedElement::kHybrid;
  if (hybrid) {
    m.uniform_type.reset();
    m.cell_types.resize(static_cast<std::size_t>(first_cell.back()));
    m.offsets.resize(static_cast<std::size_t>(first_cell.back()) + 1);
    m.offsets.back() = first_conn.back();
  } else {
    m.set_uniform(mesh::CellType::kTetrahedron);
  }
  m.connectivity.resize(static_cast<std::size_t>(first_conn.back()));
  m.labels.resize(static_cast<std::size_t>(first_cell.back()));
  const detail::SplitTables tables = detail::make_tables(grid.geometry().is_mirrored());
  tbb::parallel_for(tbb::blocked_range<std::int64_t>(0, num_leaves, 1024), [&](const auto& r) {
    const std::size_t c0 = static_cast<std::size_t>(r.begin());
    Emitter e{lattice,
              element,
              grid.geometry().is_mirrored(),
              tables,
              m.connectivity.data() + first_conn[c0],
              m.labels.data() + first_cell[c0],
              hybrid ? m.cell_types.data() + first_cell[c0] : nullptr,
              hybrid ? m.offsets.data() + first_cell[c0] : nullptr,
              first_conn[c0]};
    for (std::int64_t c = r.begin(); c != r.end(); ++c) {
      const std::size_t ci = static_cast<std::size_t>(c);
      e.emit(cells[ci], states[ci], centre_of[ci]);
    }
  });

  GradedReport& rep = out.report;
  for (const CellState& st : states) (st.transition ? rep.transition_cells : rep.plain_cells)++;
  if (hybrid) {
    for (mesh::CellType t : m.cell_types) {
      rep.tets += t == mesh::CellType::kTetrahedron;
      rep.pyramids += t == mesh::CellType::kPyramid;
      rep.hexes += t == mesh::CellType::kHexahedron;
    }
  } else {
    rep.tets = m.num_cells();
  }
  return out;
}

void recentre_nodes(GradedNodes& nodes) {
  std::vector<double>& pos = nodes.lattice.positions;
  tbb::parallel_for(tbb::blocked_range<std::size_t>(0, nodes.centres.size(), 4096),
                    [&](const auto& r) {
                      for (std::size_t i = r.begin(); i != r.end(); ++i) {
                        const auto& c = nodes.centres[i];
                        double sum[3] = {0, 0, 0};
                        int n = 0;
                        for (Index k : c.corners) {
                          if (k < 0) continue;
                          for (int a = 0; a < 3; ++a)
                            sum[a] += pos[3 * static_cast<std::size_t>(k) + a];
                          ++n;
                        }
                        for (int a = 0; a < 3; ++a)
                          pos[3 * static_cast<std::size_t>(c.node) + a] = sum[a] / n;
                      }
                    });
}

}  // namespace voxmesh::voxel
