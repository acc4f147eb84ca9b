// voxmesh_perturb_mesh: a dev tool that tangles a mesh for the optimiser's acceptance runs
// (bench/improve_acceptance.sh): reads any mesh voxmesh reads, displaces its interior
// nodes at random (validate::perturb_interior_nodes: boundary and interface nodes stay),
// writes any format voxmesh writes.
//
// Usage: voxmesh_perturb_mesh IN OUT [--fraction F] [--seed S] [--nodes P] [--json R]
//   --fraction F  largest displacement, fraction of the node's mean edge length (0.7)
//   --seed S      std::mt19937_64 seed (1)
//   --nodes P     fraction of the interior nodes moved, (0, 1] (1)
//   --json R      also write the report as a JSON object to R
// Prints the report on one line. Exit 0, 2 for usage errors, 1 when reading, perturbing
// or writing fails.
#include <cstdio>
#include <cstdlib>
#include <string>

#include "voxmesh/io/mesh_io.h"
#include "voxmesh/quality/report.h"
#include "voxmesh/validate/perturb.h"

namespace {

int usage(const char* why) {
  std::fprintf(stderr,
               "voxmesh_perturb_mesh: %s\nusage: voxmesh_perturb_mesh IN OUT [--fraction F] "
               "[--seed S] [--nodes P] [--json R]\n",
               why);
  return 2;
}

bool parse_double(const char* s, double& out) {
  char* end = nullptr;
  out = std::strtod(s, &end);
  return end != s && *end == '\0';
}

}  // namespace

int main(int argc, char** argv) {
  using namespace voxmesh;
  std::string in, out, json;
  validate::PerturbOptions options;
  options.fraction = 0.7;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    const bool has_value = i + 1 < argc;
    if (a == "--fraction" || a == "--nodes" || a == "--seed" || a == "--json") {
      if (!has_value) return usage(("missing value after " + a).c_str());
      const char* v = argv[++i];
      double x = 0;
      if (a == "--json") {
        json = v;
      } else if (!parse_double(v, x)) {
        return usage(("not a number: " + a + " " + v).c_str());
      } else if (a == "--fraction") {
        options.fraction = x;
      } else if (a == "--nodes") {
        options.node_fraction = x;
      } else if (x < 0 || x != static_cast<double>(static_cast<std::uint64_t>(x))) {
        return usage("--seed needs a non-negative integer");
      } else {
        options.seed = static_cast<std::uint64_t>(x);
      }
    } else if (!a.empty() && a[0] == '-') {
      return usage(("unknown option " + a).c_str());
    } else if (in.empty()) {
      in = a;
    } else if (out.empty()) {
      out = a;
    } else {
      return usage("more than two file names");
    }
  }
  if (in.empty() || out.empty()) return usage("IN and OUT are required");
  if (auto s = options.validate(); !s) return usage(s.message().c_str());
  if (auto s = io::check_mesh_output_path(out, 3); !s) return usage(s.message().c_str());

  io::ReadMeshOptions read_options;
  read_options.skip_foreign_cells = true;  // gmsh files carry points and lines beside tets
  auto read = io::read_mesh_with_frame(in, read_options);
  if (!read) {
    std::fprintf(stderr, "voxmesh_perturb_mesh: %s\n", read.status().message().c_str());
    return 1;
  }
  mesh::Mesh& m = read->mesh;
  auto r = validate::perturb_interior_nodes(m, options);
  if (!r) {
    std::fprintf(stderr, "voxmesh_perturb_mesh: %s\n", r.status().message().c_str());
    return 1;
  }
  io::MeshWriteOptions write_options;
  write_options.frame = read->frame;  // write back in the frame the file was in
  if (auto s = io::write_mesh(m, out, write_options); !s) {
    std::fprintf(stderr, "voxmesh_perturb_mesh: %s\n", s.message().c_str());
    return 1;
  }
  const double percent = m.num_cells() ? 100.0 * r->inverted_after / m.num_cells() : 0.0;
  std::printf(
      "cells %lld, movable nodes %lld, moved %lld, max displacement %.4f mm (%.3f of the local "
      "edge), inverted before %lld, after %lld (%.2f %%)\n",
      static_cast<long long>(m.num_cells()), static_cast<long long>(r->movable),
      static_cast<long long>(r->moved), r->max_displacement_mm, r->max_relative,
      static_cast<long long>(r->inverted_before), static_cast<long long>(r->inverted_after),
      percent);
  if (!json.empty()) {
    FILE* f = std::fopen(json.c_str(), "w");
    if (!f) {
      std::fprintf(stderr, "voxmesh_perturb_mesh: cannot write %s\n", json.c_str());
      return 1;
    }
    std::fprintf(f,
                 "{\"cells\": %lld, \"movable\": %lld, \"moved\": %lld, \"max_displacement_mm\": "
                 "%.17g, \"max_relative\": %.17g, \"inverted_before\": %lld, \"inverted_after\": "
                 "%lld, \"fraction\": %.17g, \"node_fraction\": %.17g, \"seed\": %llu}\n",
                 static_cast<long long>(m.num_cells()), static_cast<long long>(r->movable),
                 static_cast<long long>(r->moved), r->max_displacement_mm, r->max_relative,
                 static_cast<long long>(r->inverted_before),
                 static_cast<long long>(r->inverted_after), options.fraction, options.node_fraction,
                 static_cast<unsigned long long>(options.seed));
    std::fclose(f);
  }
  return 0;
}
