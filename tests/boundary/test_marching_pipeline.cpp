// Marching tetrahedra through the voxel pipeline: every corpus image (single voxel,
// sheets, edge and corner contacts, anisotropic, oblique and mirrored frames, border
// labels) gives a valid conforming mesh that keeps every connected component of every
// label; a one-voxel layer stays closed; the sphere phantom's interfaces come out closer
// to the true radii than staircase and node-shifted meshes.
#include <gtest/gtest.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <numeric>
#include <vector>

#include "util/components.h"
#include "util/synthetic.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/validate/conformity.h"
#include "voxmesh/validate/image_agreement.h"
#include "voxmesh/validate/phantom.h"

namespace voxmesh {
namespace {

using testutil::lost_components;
using testutil::mesh_components;

pipeline::VoxelMeshOptions marching_options(voxel::ElementType e = voxel::ElementType::kTet6) {
  pipeline::VoxelMeshOptions o;
  o.element = e;
  o.marching = pipeline::MarchingSettings{};
  return o;
}

class MarchingCorpus : public testing::TestWithParam<std::tuple<int, voxel::ElementType>> {};

TEST_P(MarchingCorpus, ValidConformingAndNothingLost) {
  const auto corpus = testutil::corpus();
  const auto& named = corpus[static_cast<std::size_t>(std::get<0>(GetParam()))];
  auto r = pipeline::mesh_label_image(named.image, marching_options(std::get<1>(GetParam())));
  ASSERT_TRUE(r) << named.name << ": " << r.status().message();
  EXPECT_TRUE(r->report.finish.quality.all_valid()) << named.name;
  const auto conformity = validate::check_conformity(r->mesh);
  EXPECT_TRUE(conformity.ok()) << named.name << ": "
                               << (conformity.ok() ? "" : conformity.problems().front());
  ASSERT_TRUE(r->report.marching);
  EXPECT_EQ(r->report.marching->report.degenerate_tets, 0);
  EXPECT_EQ(lost_components(r->mesh, named.image), 0) << named.name;
  for (const auto& [label, v] : validate::compare_label_volumes(r->mesh, named.image)) {
    EXPECT_GT(v.mesh, 0) << named.name << " label " << label;
  }
}

INSTANTIATE_TEST_SUITE_P(
    Images, MarchingCorpus,
    testing::Combine(testing::Range(0, static_cast<int>(testutil::corpus().size())),
                     testing::Values(voxel::ElementType::kTet5, voxel::ElementType::kTet6)));

// A one-voxel shell between two tissues (a voxelised sphere: inner and outer voxels touch
// by edges and corners where the shell steps): on the separating tet6 background no face
// of the inner tissue touches the outer, and the shell is one piece.
TEST(MarchingLayers, OneVoxelShellStaysClosed) {
  image::LabelImage img = testutil::blank(32, 32, 32);
  for (int k = 0; k < 32; ++k) {
    for (int j = 0; j < 32; ++j) {
      for (int i = 0; i < 32; ++i) {
        const double r =
            std::sqrt((i - 15.5) * (i - 15.5) + (j - 15.5) * (j - 15.5) + (k - 15.5) * (k - 15.5));
        img.at(i, j, k) = r < 8 ? 1 : (r < 9 ? 2 : (r < 13 ? 3 : 0));
      }
    }
  }
  {
    auto r = pipeline::mesh_label_image(img, marching_options(voxel::ElementType::kTet6));
    ASSERT_TRUE(r) << r.status().message();
    const mesh::Mesh& m = r->mesh;
    // Faces as sorted node triples with the label of the tet they bound.
    std::vector<std::pair<std::array<Index, 3>, Label>> faces;
    for (std::int64_t c = 0; c < m.num_cells(); ++c) {
      const Index* n = m.cell_nodes(c);
      for (int o = 0; o < 4; ++o) {
        std::array<Index, 3> f{n[(o + 1) % 4], n[(o + 2) % 4], n[(o + 3) % 4]};
        std::sort(f.begin(), f.end());
        faces.emplace_back(f, m.labels[c]);
      }
    }
    std::sort(faces.begin(), faces.end());
    int inner_outer = 0;
    for (std::size_t k = 1; k < faces.size(); ++k) {
      if (faces[k].first != faces[k - 1].first) continue;
      const Label a = faces[k - 1].second, b = faces[k].second;
      inner_outer += (a == 1 && b == 3) || (a == 3 && b == 1);
    }
    EXPECT_EQ(inner_outer, 0) << "faces shared by the inner and outer tissue";
    EXPECT_GT(r->report.marching->centre_cells, 0);
    EXPECT_EQ(r->report.marching->separation_conflicts, 0);
    EXPECT_EQ(lost_components(m, img), 0);
    // The shell is one piece.
    EXPECT_EQ(mesh_components(m)[2], 1);
  }
}

// The 4 mm sphere phantom: interface nodes are closer to the true radii than with the
// staircase and node shifting; per-label volumes near the analytic shells'.
TEST(MarchingPhantom, InterfacesCloserThanStaircaseAndShift) {
  validate::SpherePhantomOptions p;
  p.voxel_mm = 4;
  auto img = validate::make_sphere_phantom(p);
  ASSERT_TRUE(img);
  auto marching = pipeline::mesh_label_image(*img, marching_options());
  ASSERT_TRUE(marching) << marching.status().message();
  pipeline::VoxelMeshOptions stair;
  stair.element = voxel::ElementType::kTet6;
  auto staircase = pipeline::mesh_label_image(*img, stair);
  stair.shift.surface_factor = stair.shift.interface_factor = 0.3;
  auto shifted = pipeline::mesh_label_image(*img, stair);
  ASSERT_TRUE(staircase && shifted);
  auto error = [&](const mesh::Mesh& m) {
    return validate::sphere_interface_error(m, Eigen::Vector3d::Zero(), p.radii, p.voxel_mm);
  };
  const auto em = error(marching->mesh), es = error(staircase->mesh), eh = error(shifted->mesh);
  EXPECT_LT(em.mean, es.mean);
  EXPECT_LT(em.mean, eh.mean);
  EXPECT_TRUE(validate::check_conformity(marching->mesh).ok());
  // Per-label volume against the analytic shells.
  const double pi = std::acos(-1.0);
  for (const auto& s : marching->report.finish.quality.per_label) {
    const double ro = p.radii[s.label - 1], ri = s.label > 1 ? p.radii[s.label - 2] : 0;
    const double exact = 4.0 / 3 * pi * (ro * ro * ro - ri * ri * ri);
    // Labels 2 and 3 (2 and 6 mm) are thinner than two 4 mm voxels: the image itself
    // holds them only in part.
    if (s.label == 1 || s.label == 4) {
      EXPECT_NEAR(s.volume / exact, 1.0, 0.03) << "label " << s.label;
    }
  }
}

}  // namespace
}  // namespace voxmesh
