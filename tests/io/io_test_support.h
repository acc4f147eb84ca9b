// Small pieces shared by the io suites that check files with independent readers: Python
// scripts run by /usr/bin/python3 (meshio, numpy), and the test meshes of the frame,
// attribute and surface suites.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <string>
#include <vector>

#include "util/process.h"
#include "voxmesh/mesh/mesh.h"

namespace voxmesh::io::testing {

// True when /usr/bin/python3 imports every module of `modules` ("meshio, numpy").
inline bool have_python(const std::string& modules) {
  return testutil::program_available("/usr/bin/python3") &&
         testutil::run_process({"/usr/bin/python3", "-c", "import " + modules}).exit_code == 0;
}
inline bool have_meshio() {
  static const bool ok = have_python("meshio, numpy");
  return ok;
}

// Writes `script` into `dir` as `name` and runs it with `args`; stdout on success, else
// an ADD_FAILURE with stderr and an empty string.
inline std::string run_python(const testutil::TempDir& dir, const std::string& name,
                              const std::string& script, const std::vector<std::string>& args) {
  const std::string file = dir.file(name);
  std::ofstream(file) << script;
  std::vector<std::string> argv = {"/usr/bin/python3", file};
  argv.insert(argv.end(), args.begin(), args.end());
  const testutil::ProcessResult r = testutil::run_process(argv);
  if (r.exit_code != 0) {
    ADD_FAILURE() << name << " failed (" << r.exit_code << "):\n" << r.out << r.err;
    return "";
  }
  return r.out;
}

// "%.17g": what Python's "%.17g" % v prints too, so lines compare as text.
inline std::string g17(double v) {
  char buf[40];
  std::snprintf(buf, sizeof buf, "%.17g", v);
  return buf;
}

// 2 x 1 x 1 hexahedra of 1 x 1 x 1 mm at an offset from the origin (so that a flip of x
// and y shows in every coordinate), labels 1 and 2.
inline mesh::Mesh two_hexes() {
  mesh::Mesh m;
  for (int k = 0; k <= 1; ++k)
    for (int j = 0; j <= 1; ++j)
      for (int i = 0; i <= 2; ++i) m.points.insert(m.points.end(), {10.25 + i, -3.5 + j, 7.0 + k});
  auto n = [](int i, int j, int k) { return static_cast<Index>(i + 3 * (j + 2 * k)); };
  for (int i = 0; i < 2; ++i) {
    const Index hex[8] = {n(i, 0, 0), n(i + 1, 0, 0), n(i + 1, 1, 0), n(i, 1, 0),
                          n(i, 0, 1), n(i + 1, 0, 1), n(i + 1, 1, 1), n(i, 1, 1)};
    m.add_cell(mesh::CellType::kHexahedron, hex, static_cast<Label>(i + 1));
  }
  return m;
}

// The closed surface of the box [0, 2] x [0, 1] x [0, 1] (12 lattice nodes), every face
// wound outward: bottom and top as 4 quads (label 1), front and back as 8 triangles
// (label 2), the two ends as 2 quads (label 3). Cells interleaved by type and label.
// Areas 4, 4, 2; enclosed volume 2.
inline mesh::Mesh box_surface() {
  mesh::Mesh m;
  for (int k = 0; k <= 1; ++k)
    for (int j = 0; j <= 1; ++j)
      for (int i = 0; i <= 2; ++i) m.points.insert(m.points.end(), {1.0 * i, 1.0 * j, 1.0 * k});
  auto n = [](int i, int j, int k) { return static_cast<Index>(i + 3 * (j + 2 * k)); };
  // A square by its corners in cyclic order, wound so that its normal points away from
  // the box centre (1, 0.5, 0.5).
  auto add_square = [&](std::array<Index, 4> q, Label label, bool as_triangles) {
    const double* a = m.point(q[0]);
    const double* b = m.point(q[1]);
    const double* c = m.point(q[2]);
    const double u[3] = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
    const double v[3] = {c[0] - a[0], c[1] - a[1], c[2] - a[2]};
    const double normal[3] = {u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2],
                              u[0] * v[1] - u[1] * v[0]};
    const double out[3] = {a[0] - 1.0, a[1] - 0.5, a[2] - 0.5};
    if (normal[0] * out[0] + normal[1] * out[1] + normal[2] * out[2] < 0) std::swap(q[1], q[3]);
    if (as_triangles) {
      const Index t1[3] = {q[0], q[1], q[2]};
      const Index t2[3] = {q[0], q[2], q[3]};
      m.add_cell(mesh::CellType::kTriangle, t1, label);
      m.add_cell(mesh::CellType::kTriangle, t2, label);
    } else {
      m.add_cell(mesh::CellType::kQuad, q.data(), label);
    }
  };
  for (int i = 0; i < 2; ++i) {
    add_square({n(i, 0, 0), n(i + 1, 0, 0), n(i + 1, 1, 0), n(i, 1, 0)}, 1, false);  // bottom
    add_square({n(i, 0, 0), n(i + 1, 0, 0), n(i + 1, 0, 1), n(i, 0, 1)}, 2, true);   // front
    add_square({n(i, 0, 1), n(i + 1, 0, 1), n(i + 1, 1, 1), n(i, 1, 1)}, 1, false);  // top
    add_square({n(i, 1, 0), n(i + 1, 1, 0), n(i + 1, 1, 1), n(i, 1, 1)}, 2, true);   // back
  }
  add_square({n(0, 0, 0), n(0, 1, 0), n(0, 1, 1), n(0, 0, 1)}, 3, false);  // x = 0
  add_square({n(2, 0, 0), n(2, 1, 0), n(2, 1, 1), n(2, 0, 1)}, 3, false);  // x = 2
  return m;
}

}  // namespace voxmesh::io::testing
