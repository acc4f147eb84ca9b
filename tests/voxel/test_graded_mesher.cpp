// Graded meshes: every hanging-node configuration of a transition cell, meshed with its
// neighbours (finer, same level or none), is conforming, positive, within the stated
// angle bound and exact in volume; then the corpus through the whole pipeline.
#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <array>
#include <cmath>
#include <set>

#include "util/synthetic.h"
#include "voxmesh/pipeline/voxel_mesher.h"
#include "voxmesh/quality/report.h"
#include "voxmesh/validate/conformity.h"
#include "voxmesh/validate/image_agreement.h"
#include "voxmesh/voxel/graded_mesher.h"
#include "voxmesh/voxel/octree.h"

namespace voxmesh {
namespace {

using voxel::GradedElement;

constexpr GradedElement kGradedElements[] = {GradedElement::kTet5, GradedElement::kTet6,
                                             GradedElement::kHybrid};

// The 6 face and 12 edge neighbour blocks of the centre cell, as offsets in {-1, 0, 1}^3.
struct Neighbours {
  std::vector<std::array<int, 3>> faces, edges;
  Neighbours() {
    for (int a = 0; a < 3; ++a)
      for (int s : {-1, 1}) {
        std::array<int, 3> d{0, 0, 0};
        d[a] = s;
        faces.push_back(d);
      }
    for (int a = 0; a < 3; ++a)
      for (int b = a + 1; b < 3; ++b)
        for (int sa : {-1, 1})
          for (int sb : {-1, 1}) {
            std::array<int, 3> d{0, 0, 0};
            d[a] = sa;
            d[b] = sb;
            edges.push_back(d);
          }
  }
  // Edges of face f: those sharing its non-zero offset.
  bool edge_of_face(int e, int f) const {
    for (int a = 0; a < 3; ++a)
      if (faces[f][a] != 0 && edges[e][a] == faces[f][a]) return true;
    return false;
  }
};

// A level-1 cell (2 x 2 x 2 voxels, label 1) at voxel `c0` on every axis, with its face
// neighbour blocks fine (mixed labels: level 0) where `split` says, edge neighbour blocks
// fine where a hanging midpoint is wanted that no split face gives, and every other
// neighbour block (corners too) either label 1 (level-1 cells) or background.
image::LabelImage transition_case(const Neighbours& nb, int split, int mids, int c0,
                                  bool others_tissue) {
  const int n = c0 + 4;
  image::LabelImage im = testutil::blank(n, n, n);
  auto fill = [&](const std::array<int, 3>& d, bool fine) {
    const int x0 = c0 + 2 * d[0], y0 = c0 + 2 * d[1], z0 = c0 + 2 * d[2];
    for (int k = z0; k < z0 + 2; ++k)
      for (int j = y0; j < y0 + 2; ++j)
        for (int i = x0; i < x0 + 2; ++i) im.at(i, j, k) = 1;
    // The voxel farthest from the centre cell gets another label: the block stays fine.
    if (fine) {
      im.at(x0 + (d[0] >= 0 ? 1 : 0), y0 + (d[1] >= 0 ? 1 : 0), z0 + (d[2] >= 0 ? 1 : 0)) = 2;
    }
  };
  fill({0, 0, 0}, false);
  std::vector<char> done_face(6, 0), done_edge(12, 0);
  for (int f = 0; f < 6; ++f)
    if (split & (1 << f)) fill(nb.faces[f], true), done_face[f] = 1;
  for (int e = 0; e < 12; ++e) {
    if (!(mids & (1 << e))) continue;
    bool given = false;
    for (int f = 0; f < 6; ++f) given |= (split & (1 << f)) && nb.edge_of_face(e, f);
    if (!given) fill(nb.edges[e], true), done_edge[e] = 1;
  }
  if (others_tissue) {
    for (int f = 0; f < 6; ++f)
      if (!done_face[f]) fill(nb.faces[f], false);
    for (int e = 0; e < 12; ++e)
      if (!done_edge[e]) fill(nb.edges[e], false);
    for (int dz : {-1, 1})
      for (int dy : {-1, 1})
        for (int dx : {-1, 1}) fill({dx, dy, dz}, false);
  }
  return im;
}

struct CaseResult {
  bool ok = true;
  std::string why;
};

CaseResult check_case(const image::LabelImage& im, GradedElement element, const Neighbours& nb,
                      int split, int mids, int c0) {
  CaseResult r;
  auto fail = [&](const std::string& why) {
    r.ok = false;
    r.why = why;
    return r;
  };
  voxel::BrickOptions bo;
  auto grid = voxel::BrickGrid::create(im, bo);
  if (!grid) return fail(grid.status().message());
  voxel::OctreeOptions oo;
  oo.max_level = 1;
  auto tree = voxel::CellOctree::build(*grid, oo);
  if (!tree) return fail(tree.status().message());
  if (tree->level_at(c0, c0, c0) != 1) return fail("the centre block is not a level-1 cell");
  auto graded = voxel::emit_graded_elements(*grid, *tree, element);
  if (!graded) return fail(graded.status().message());
  mesh::Mesh m = std::move(graded->mesh);
  m.points = graded->nodes.lattice.positions;

  // The configuration is the intended one: a node at each wanted midpoint and split-face
  // centre of the centre cell, none at the others.
  std::set<std::array<double, 3>> at;
  for (std::int64_t p = 0; p < m.num_points(); ++p)
    at.insert({m.point(p)[0], m.point(p)[1], m.point(p)[2]});
  auto point_of = [&](const std::array<int, 3>& d) {
    std::array<double, 3> x;
    for (int a = 0; a < 3; ++a) x[a] = c0 + 1 + d[a];
    return x;
  };
  for (int e = 0; e < 12; ++e) {
    if (at.count(point_of(nb.edges[e])) != ((mids >> e) & 1u))
      return fail("edge midpoint " + std::to_string(e) + " not as configured");
  }
  for (int f = 0; f < 6; ++f) {
    if ((split >> f) & 1 && !at.count(point_of(nb.faces[f])))
      return fail("split face centre " + std::to_string(f) + " missing");
  }

  const auto conformity = validate::check_conformity(m);
  if (!conformity.ok()) return fail("not conforming: " + conformity.problems().front());
  const quality::QualityReport q = quality::measure_quality(m);
  if (!q.all_valid()) return fail(std::to_string(q.total.inverted) + " invalid cells");
  if (q.total.tets > 0 && q.total.min_dihedral_deg < voxel::kTransitionMinDihedralDeg - 1e-9)
    return fail("dihedral " + std::to_string(q.total.min_dihedral_deg));
  std::int64_t tissue = 0;
  for (Label l : im.labels()) tissue += l != kBackground;
  if (std::abs(q.total.volume - static_cast<double>(tissue)) > 1e-9 * tissue)
    return fail("volume " + std::to_string(q.total.volume) + " != " + std::to_string(tissue));
  return r;
}

class TransitionCases : public testing::TestWithParam<GradedElement> {};

// 6210 hanging-node configurations (6 split-face bits, 12 midpoint bits, a split face's
// edges always hanging) x neighbours that are level-1 cells or background x the cell at
// an odd and an even position on its scale (the parity rules of the plain faces).
TEST_P(TransitionCases, EveryHangingNodeConfigurationWithEveryNeighbourhood) {
  const Neighbours nb;
  std::int64_t cases = 0;
  for (int split = 0; split < 64; ++split) {
    int required = 0;
    for (int e = 0; e < 12; ++e)
      for (int f = 0; f < 6; ++f)
        if ((split & (1 << f)) && nb.edge_of_face(e, f)) required |= 1 << e;
    for (int mids = 0; mids < 4096; ++mids) {
      if ((mids & required) != required) continue;
      for (int c0 : {2, 4}) {
        for (bool others : {false, true}) {
          const auto im = transition_case(nb, split, mids, c0, others);
          const CaseResult r = check_case(im, GetParam(), nb, split, mids, c0);
          ASSERT_TRUE(r.ok) << "split " << split << " mids " << mids << " at " << c0
                            << (others ? " among cells" : " alone") << ": " << r.why;
          ++cases;
        }
      }
    }
  }
  EXPECT_EQ(cases, 6210 * 4);
}

INSTANTIATE_TEST_SUITE_P(Graded, TransitionCases, testing::ValuesIn(kGradedElements),
                         [](const testing::TestParamInfo<GradedElement>& i) {
                           return std::string(voxel::graded_element_name(i.param));
                         });

// The corpus (single voxels, sheets, edge and corner contacts, anisotropic, oblique and
// mirrored frames, labels on the border) through the pipeline, plain and shifted.
struct PipelineCase {
  std::string image;
  voxel::ElementType element;  // kHex: hybrid
  int e_min, level;
  double shift;
};

class GradedPipeline : public testing::TestWithParam<PipelineCase> {};

image::LabelImage graded_corpus_image(const std::string& name) {
  for (auto& im : testutil::corpus())
    if (im.name == name) return im.image;
  ADD_FAILURE() << name;
  return {};
}

TEST_P(GradedPipeline, ConformingValidExactAndWithinTheBound) {
  const PipelineCase& c = GetParam();
  const auto image = graded_corpus_image(c.image);
  pipeline::VoxelMeshOptions o;
  o.element = c.element;
  o.bricks.e_min = c.e_min;
  o.octree.max_level = c.level;
  o.shift.surface_factor = o.shift.interface_factor = c.shift;
  auto r = pipeline::mesh_label_image(image, o);
  if (!r && r.status().code() == ErrorCode::kEmptyLabels) {
    GTEST_SKIP() << "no brick of e_min " << c.e_min << " has a tissue majority";
  }
  ASSERT_TRUE(r) << r.status().message();
  ASSERT_TRUE(r->report.octree.has_value());
  EXPECT_TRUE(r->report.finish.quality.all_valid());
  const auto conformity = validate::check_conformity(r->mesh);
  for (const auto& p : conformity.problems()) ADD_FAILURE() << p;
  if (c.shift > 0) return;
  // Unshifted: the angle bound of cubic cells holds physically for isotropic spacing when
  // no brick is clipped by the image border (those are boxes, as in the isotropic mesh).
  bool cubic = image.geometry().spacing().maxCoeff() == image.geometry().spacing().minCoeff();
  for (int a = 0; a < 3; ++a) cubic &= image.size()[a] % c.e_min == 0;
  if (cubic && r->report.finish.quality.total.tets > 0) {
    EXPECT_GE(r->report.finish.quality.total.min_dihedral_deg,
              voxel::kTransitionMinDihedralDeg - 1e-9);
  }
  if (c.e_min == 1) {
    for (const auto& [label, v] : validate::compare_label_volumes(r->mesh, image))
      EXPECT_NEAR(v.mesh, v.image, 1e-9 * v.image) << "label " << label;
    const auto centroids = validate::check_centroid_labels(r->mesh, image);
    EXPECT_TRUE(centroids.ok()) << centroids.wrong_label << " wrong, " << centroids.outside_image
                                << " outside";
  }
}

std::vector<PipelineCase> pipeline_cases() {
  std::vector<PipelineCase> cases;
  for (const auto& im : testutil::corpus())
    for (auto t : {voxel::ElementType::kTet5, voxel::ElementType::kTet6, voxel::ElementType::kHex})
      for (int e : {1, 2})
        for (int level : {1, 2})
          for (double shift : {0.0, 0.3}) cases.push_back({im.name, t, e, level, shift});
  return cases;
}

INSTANTIATE_TEST_SUITE_P(Corpus, GradedPipeline, testing::ValuesIn(pipeline_cases()),
                         [](const testing::TestParamInfo<PipelineCase>& i) {
                           const auto& c = i.param;
                           std::string name =
                               c.image + "_" +
                               voxel::graded_element_name(pipeline::graded_element(c.element)) +
                               "_e" + std::to_string(c.e_min) + "_l" + std::to_string(c.level) +
                               (c.shift > 0 ? "_shift" : "");
                           for (auto& ch : name)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return name;
                         });

// A large same-label region: far fewer elements than the isotropic mesh, with a small
// bandwidth from the slice numbering, and the same bytes for any thread count.
TEST(GradedMesh, FewerElementsSameBytesAnyThreads) {
  image::LabelImage im = testutil::blank(48, 48, 48);
  for (int k = 0; k < 48; ++k)
    for (int j = 0; j < 48; ++j)
      for (int i = 0; i < 48; ++i) {
        const double r2 =
            (i - 23.5) * (i - 23.5) + (j - 23.5) * (j - 23.5) + (k - 23.5) * (k - 23.5);
        if (r2 < 22 * 22) im.at(i, j, k) = r2 < 14 * 14 ? 1 : 2;
      }
  pipeline::VoxelMeshOptions iso;
  iso.element = voxel::ElementType::kTet5;
  auto flat = pipeline::mesh_label_image(im, iso);
  ASSERT_TRUE(flat);
  for (auto t : {voxel::ElementType::kTet6, voxel::ElementType::kHex}) {
    pipeline::VoxelMeshOptions o = iso;
    o.element = t;
    o.octree.max_level = 3;
    std::vector<Index> first;
    for (int threads : {1, 2, 3}) {
      tbb::global_control limit(tbb::global_control::max_allowed_parallelism, threads);
      auto g = pipeline::mesh_label_image(im, o);
      ASSERT_TRUE(g);
      EXPECT_LT(g->mesh.num_cells() * 3, flat->mesh.num_cells() * 2);
      EXPECT_LT(g->report.finish.bandwidth, 4 * 49 * 49);
      if (first.empty()) {
        first = g->mesh.connectivity;
      } else {
        EXPECT_EQ(g->mesh.connectivity, first);
      }
    }
  }
}

}  // namespace
}  // namespace voxmesh
