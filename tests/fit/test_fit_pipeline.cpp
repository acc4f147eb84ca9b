// The fit pipelines (fit_structure.h, fit_knee.h) on synthetic knees with known truth:
// the stages chain, the fitted mesh keeps the template's connectivity and carries the
// patient's labels, mirrored frames give the same fit, shared labels are told apart, and
// every bad input is a clear error, never a mesh.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>
#include <string>
#include <vector>

#include "voxmesh/fit/fit_knee.h"
#include "voxmesh/fit/fit_structure.h"
#include "voxmesh/image/geometry.h"
#include "voxmesh/templates/knee_phantom.h"
#include "voxmesh/templates/open_ends.h"
#include "voxmesh/templates/template.h"
#include "voxmesh/templates/voxelise.h"

namespace voxmesh::fit {
namespace {

const std::string kPipelineTemplates = std::string(VOXMESH_TEST_DATA) + "/../../templates";

// One synthetic knee at 1 mm (seed 2), shared by the tests of this file.
const templates::KneePhantom& pipeline_phantom() {
  static const templates::KneePhantom* phantom = [] {
    templates::KneePhantomOptions o;
    o.templates = kPipelineTemplates;
    o.seed = 2;
    o.voxel_mm = 1.0;
    auto ph = templates::make_knee_phantom(o);
    EXPECT_TRUE(ph) << ph.status().message();
    return new templates::KneePhantom(std::move(*ph));
  }();
  return *phantom;
}

templates::Template pipeline_template(const std::string& file) {
  auto list = templates::read_templates(kPipelineTemplates + "/" + file);
  EXPECT_TRUE(list) << list.status().message();
  return (*list)[0];
}

// Quick settings for tests: a coarse pre-mesh, fewer iterations.
FitOptions pipeline_options() {
  FitOptions o;
  o.mesh.size_mm = 2.0;
  return o;
}

// The same voxels in a mirrored frame: axis 0 reversed (index i -> n - 1 - i), the
// direction's first column negated and the origin moved to the old last voxel, so every
// voxel keeps its physical centre.
image::LabelImage pipeline_mirrored(const image::LabelImage& in) {
  const auto& g = in.geometry();
  Eigen::Matrix3d direction = g.direction();
  direction.col(0) *= -1;
  const Eigen::Vector3d origin =
      g.index_to_physical(Eigen::Vector3d(double(g.size()[0] - 1), 0, 0));
  auto geometry = image::ImageGeometry::create(g.size(), g.spacing(), origin, direction);
  EXPECT_TRUE(geometry) << geometry.status().message();
  image::LabelImage out(*geometry);
  const auto& n = g.size();
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i)
        out.labels()[(n[0] - 1 - i) + n[0] * (j + n[1] * k)] =
            in.labels()[i + n[0] * (j + n[1] * k)];
  return out;
}

TEST(FitPipeline, MeniscusFitKeepsConnectivityAndCarriesThePatientLabel) {
  const auto& ph = pipeline_phantom();
  const auto t = pipeline_template("medial_meniscus.json");
  auto fit = fit_structure(t, nullptr, ph.image, 10, {}, pipeline_options());
  ASSERT_TRUE(fit) << fit.status().message();
  const auto& r = fit->report;
  EXPECT_TRUE(r.connectivity_kept);
  EXPECT_EQ(r.fitted_quality.inverted, 0);
  for (Label l : fit->mesh.labels) ASSERT_EQ(l, 10);
  EXPECT_EQ(fit->mesh.label_names.at(10), "medial_meniscus");
  // The registration alone already overlaps the structure; the repair does not lose it.
  EXPECT_GT(r.mapped_score.dice, 0.6);
  EXPECT_GT(r.fitted_score.dice, 0.7);
  EXPECT_GE(r.fitted_score.dice, r.mapped_score.dice - 0.02);
  EXPECT_LT(r.fitted_score.distance.mean, 1.0);  // mm, at 1 mm voxels
  // The template's surface sets and point data travel with the nodes.
  EXPECT_FALSE(fit->mesh.face_sets.empty());
  EXPECT_NE(fit->mesh.point_data.find("surface_tags"), nullptr);
  EXPECT_TRUE(fit->mesh.check_invariants().is_ok());
  EXPECT_GT(r.seconds.registration, 0);
  EXPECT_GT(r.seconds.total, r.seconds.registration);
}

TEST(FitPipeline, MirroredFrameGivesTheSameFit) {
  const auto& ph = pipeline_phantom();
  const auto t = pipeline_template("medial_meniscus.json");
  FitOptions o = pipeline_options();
  o.repair = false;  // the registration is what sees the frame; the repair has its own tests
  auto a = fit_structure(t, nullptr, ph.image, 10, {}, o);
  ASSERT_TRUE(a) << a.status().message();
  const image::LabelImage mirrored = pipeline_mirrored(ph.image);
  ASSERT_TRUE(mirrored.geometry().is_mirrored() != ph.image.geometry().is_mirrored());
  auto b = fit_structure(t, nullptr, mirrored, 10, {}, o);
  ASSERT_TRUE(b) << b.status().message();
  ASSERT_EQ(a->mesh.points.size(), b->mesh.points.size());
  double worst = 0;
  for (std::size_t i = 0; i < a->mesh.points.size(); ++i)
    worst = std::max(worst, std::abs(a->mesh.points[i] - b->mesh.points[i]));
  EXPECT_LT(worst, 0.1) << "mm";
  EXPECT_NEAR(a->report.mapped_score.dice, b->report.mapped_score.dice, 0.01);
}

// A femur whose shaft the image cuts at another height than the template's (the OAI knees:
// 6-45 mm longer): the fit follows the label past the mapped cut and re-makes the template
// with the patient's length, both ways.
TEST(FitPipeline, BoneShaftTakesThePatientsLength) {
  const auto femur = pipeline_template("distal_femur.json");
  FitOptions o = pipeline_options();
  o.repair = false;
  for (const double cut : {75.0, 40.0}) {
    auto patient_template = templates::with_open_end(femur, "shaft.cut_top", cut);
    ASSERT_TRUE(patient_template) << patient_template.status().message();
    templates::VoxeliseOptions vo;
    vo.voxel_mm = 1.0;
    auto patient = templates::voxelise({*patient_template}, vo);
    ASSERT_TRUE(patient) << patient.status().message();
    auto fit = fit_structure(femur, nullptr, patient->image, femur.label, {}, o);
    ASSERT_TRUE(fit) << fit.status().message();
    const auto& ends = fit->report.open_ends;
    ASSERT_EQ(ends.size(), 1u) << ends.dump();
    EXPECT_TRUE(ends[0]["adapted"].get<bool>()) << ends.dump();
    EXPECT_NEAR(ends[0]["fitted_level"].get<double>(), cut, 3.0) << ends.dump();
    EXPECT_TRUE(fit->report.connectivity_kept);
    EXPECT_EQ(fit->report.mapped_quality.inverted, 0);
    EXPECT_GT(fit->report.mapped_score.dice, 0.95) << "cut " << cut;
    // The mesh reaches the patient's end: its highest node lies within 3 mm of the cut.
    const auto& frame = std::get<templates::FemurParams>(femur.params).frame;
    double top = -1e9;
    for (std::int64_t p = 0; p < fit->mesh.num_points(); ++p) {
      const double* x = fit->mesh.point(p);
      top = std::max(top, frame.to_local(Eigen::Vector3d(x[0], x[1], x[2])).z());
    }
    EXPECT_NEAR(top, cut, 3.0);
    std::printf("[ open end ] patient cut %.1f: fitted %.2f, mapped Dice %.4f, top node %.2f\n",
                cut, ends[0]["fitted_level"].get<double>(), fit->report.mapped_score.dice, top);
  }
}

TEST(FitPipeline, BadInputsAreErrorsNeverMeshes) {
  const auto& ph = pipeline_phantom();
  const auto meniscus = pipeline_template("medial_meniscus.json");
  FitOptions o = pipeline_options();
  // A label without voxels.
  auto empty = fit_structure(meniscus, nullptr, ph.image, 42, {}, o);
  ASSERT_FALSE(empty);
  EXPECT_EQ(empty.status().code(), ErrorCode::kEmptyLabels);
  EXPECT_NE(empty.status().message().find("label 42"), std::string::npos);
  // The background.
  auto background = fit_structure(meniscus, nullptr, ph.image, 0, {}, o);
  ASSERT_FALSE(background);
  EXPECT_EQ(background.status().code(), ErrorCode::kInvalidArgument);
  // A meniscus template onto the femur: some 40 times its volume.
  auto apart = fit_structure(meniscus, nullptr, ph.image, 5, {}, o);
  ASSERT_FALSE(apart);
  EXPECT_EQ(apart.status().code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(apart.status().message().find("differ too much in size"), std::string::npos)
      << apart.status().message();
  // A template mesh without volume cells.
  mesh::Mesh flat;
  flat.points = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const Index tri[3] = {0, 1, 2};
  flat.set_uniform(mesh::CellType::kTriangle);
  flat.add_cell(mesh::CellType::kTriangle, tri, 1);
  auto surface = fit_structure(meniscus, &flat, ph.image, 10, {}, o);
  ASSERT_FALSE(surface);
  EXPECT_EQ(surface.status().code(), ErrorCode::kInvalidArgument);
}

// A parent's map (FitContext::premap) places the template first: the registration starts
// from the identity there, and the fit's map is its own after the parent's.
TEST(FitPipeline, ParentsMapPlacesTheTemplateFirst) {
  const auto& ph = pipeline_phantom();
  const auto t = pipeline_template("medial_meniscus.json");
  FitOptions o = pipeline_options();
  o.repair = false;
  // The patient's meniscus moved by 6 mm; the "parent" knows it.
  const Eigen::Vector3d shift(6, -3, 2);
  image::LabelImage moved = ph.image;
  const auto& g = ph.image.geometry();
  const Eigen::Vector3d steps = g.direction().transpose() * shift;  // whole voxels (1 mm)
  const auto& n = g.size();
  std::fill(moved.labels().begin(), moved.labels().end(), Label(0));
  for (std::int64_t k = 0; k < n[2]; ++k)
    for (std::int64_t j = 0; j < n[1]; ++j)
      for (std::int64_t i = 0; i < n[0]; ++i) {
        if (ph.image.labels()[i + n[0] * (j + n[1] * k)] != 10) continue;
        const std::int64_t a = i + std::llround(steps[0]), b = j + std::llround(steps[1]),
                           c = k + std::llround(steps[2]);
        if (a >= 0 && b >= 0 && c >= 0 && a < n[0] && b < n[1] && c < n[2])
          moved.labels()[a + n[0] * (b + n[1] * c)] = 10;
      }
  FitContext context;
  context.premap = [&shift](const Eigen::Vector3d& x) { return Eigen::Vector3d(x + shift); };
  context.premap_name = "the parent";
  auto fit = fit_structure(t, nullptr, moved, 10, {}, o, context);
  ASSERT_TRUE(fit) << fit.status().message();
  const auto& stages = fit->report.registration.at("stages");
  EXPECT_NE(stages[0].at("stop").get<std::string>().find("the parent"), std::string::npos);
  EXPECT_TRUE(fit->report.connectivity_kept);
  EXPECT_EQ(fit->report.mapped_quality.inverted, 0);
  // As good as the fit of the unmoved meniscus without a parent.
  auto plain = fit_structure(t, nullptr, ph.image, 10, {}, o);
  ASSERT_TRUE(plain);
  EXPECT_GT(fit->report.mapped_score.dice, plain->report.mapped_score.dice - 0.02);
  // The whole map includes the parent's: the template's centroid lands near the moved one's.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero(), mapped = Eigen::Vector3d::Zero();
  for (std::int64_t p = 0; p < plain->mesh.num_points(); ++p) {
    centre +=
        Eigen::Vector3d(plain->mesh.point(p)[0], plain->mesh.point(p)[1], plain->mesh.point(p)[2]);
    mapped += Eigen::Vector3d(fit->mesh.point(p)[0], fit->mesh.point(p)[1], fit->mesh.point(p)[2]);
  }
  const double np = double(plain->mesh.num_points());
  EXPECT_LT(((mapped - centre) / np - g.direction() * steps).norm(), 1.0);

  // A parent's placement 60 mm off overlaps nothing: the own starts are scored after all.
  FitContext off;
  off.premap = [](const Eigen::Vector3d& x) {
    return Eigen::Vector3d(x + Eigen::Vector3d(60, 0, 0));
  };
  auto recovered = fit_structure(t, nullptr, ph.image, 10, {}, o, off);
  ASSERT_TRUE(recovered) << recovered.status().message();
  EXPECT_TRUE(recovered->report.registration.at("options").contains("fallback"));
  EXPECT_GT(recovered->report.mapped_score.dice, plain->report.mapped_score.dice - 0.05);
}

TEST(FitKneeMap, ParsesRolesAndRefusesBadEntries) {
  auto m = parse_knee_map("femur=5,medial_meniscus=10");
  ASSERT_TRUE(m) << m.status().message();
  ASSERT_EQ(m->size(), 2u);
  EXPECT_EQ((*m)[1].role, "medial_meniscus");
  EXPECT_EQ((*m)[1].label, 10);
  for (const char* bad : {"", "femur", "femur=0", "femur=70000", "femur=5x", "patella=7",
                          "femur=5,femur=6", "femur=5,,tibia=6"}) {
    auto r = parse_knee_map(bad);
    EXPECT_FALSE(r) << bad;
    if (!r) {
      EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument) << bad;
    }
  }
  EXPECT_EQ(default_knee_map().size(), knee_roles().size());
  auto knee = templates::read_templates(kPipelineTemplates + "/default_right_knee.json");
  ASSERT_TRUE(knee);
  const std::map<std::string, std::string> expected = {{"femur", "distal_femur"},
                                                       {"tibia", "proximal_tibia"}};
  for (const auto& role : knee_roles()) {
    auto t = template_for_role(*knee, role);
    ASSERT_TRUE(t) << role;
    EXPECT_EQ((*t)->name, expected.count(role) ? expected.at(role) : role);
  }
}

// Two structures of one label (the OAI layout: both tibial cartilages label 4) are fitted
// onto the label's two parts, each onto its own side.
TEST(FitKnee, SharedLabelPartsGoToTheirOwnStructures) {
  const auto& ph = pipeline_phantom();
  image::LabelImage shared = ph.image;
  for (Label& l : shared.labels())
    if (l == 2 || l == 3) l = 4;
  KneeFitOptions o;
  o.structure = pipeline_options();
  o.structure.repair = false;
  auto knee = templates::read_templates(kPipelineTemplates + "/default_right_knee.json");
  ASSERT_TRUE(knee);
  auto fit =
      fit_knee(*knee, shared,
               {{"tibia", 6}, {"medial_tibial_cartilage", 4}, {"lateral_tibial_cartilage", 4}}, o);
  ASSERT_TRUE(fit) << fit.status().message();
  ASSERT_EQ(fit->report.structures.size(), 3u);
  // Each cartilage lies on its own side: the centroid of its cells' nodes is nearer to the
  // centroid of its own original label than to the other's.
  auto label_centroid = [&](Label label) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double count = 0;
    const auto& n = ph.image.size();
    for (std::int64_t v = 0; v < ph.image.num_voxels(); ++v) {
      if (ph.image.labels()[v] != label) continue;
      sum += ph.image.geometry().index_to_physical(
          Eigen::Vector3d(double(v % n[0]), double((v / n[0]) % n[1]), double(v / (n[0] * n[1]))));
      ++count;
    }
    return Eigen::Vector3d(sum / count);
  };
  const Eigen::Vector3d medial = label_centroid(2), lateral = label_centroid(3);
  std::int64_t first_cell = 0;
  for (const auto& r : fit->report.structures) {
    Eigen::Vector3d sum = Eigen::Vector3d::Zero();
    double count = 0;
    for (std::int64_t c = first_cell; c < first_cell + r.cells; ++c)
      for (int k = 0; k < fit->mesh.cell_size(c); ++k) {
        const double* x = fit->mesh.point(fit->mesh.cell_nodes(c)[k]);
        sum += Eigen::Vector3d(x[0], x[1], x[2]);
        ++count;
      }
    first_cell += r.cells;
    const Eigen::Vector3d centre = sum / count;
    if (r.name == "proximal_tibia") continue;
    EXPECT_EQ(r.patient_label, 4);
    const bool nearer_medial = (centre - medial).norm() < (centre - lateral).norm();
    EXPECT_EQ(nearer_medial, r.name == "medial_tibial_cartilage") << r.name;
    EXPECT_GT(r.fitted_score.dice, 0.5) << r.name << " " << r.registration.dump();
  }
  EXPECT_EQ(fit->mesh.label_names.at(4), "tibial_cartilage");
  // Without the tibia, the parts cannot be told apart.
  auto alone =
      fit_knee(*knee, shared, {{"medial_tibial_cartilage", 4}, {"lateral_tibial_cartilage", 4}}, o);
  ASSERT_FALSE(alone);
  EXPECT_NE(alone.status().message().find("tibia"), std::string::npos);
}

// A cartilage is registered with its bone first (the union of both), then alone from
// there; with cartilage_with_bone off, alone with the bone's linear map among its starts.
TEST(FitKnee, CartilageStartsFromItsBone) {
  const auto& ph = pipeline_phantom();
  auto knee = templates::read_templates(kPipelineTemplates + "/default_right_knee.json");
  ASSERT_TRUE(knee);
  for (const bool with_bone : {true, false}) {
    KneeFitOptions o;
    o.structure = pipeline_options();
    o.structure.repair = false;
    o.cartilage_with_bone = with_bone;
    auto fit = fit_knee(*knee, ph.image, {{"tibia", 6}, {"medial_tibial_cartilage", 2}}, o);
    ASSERT_TRUE(fit) << fit.status().message();
    const auto& cartilage = fit->report.structures.at(1);
    const std::string starts = cartilage.registration.at("stages")[0].at("stop");
    if (with_bone) {
      EXPECT_FALSE(cartilage.parent_registration.is_null());
      EXPECT_EQ(cartilage.registration.at("initial_candidate"), "with proximal_tibia");
    } else {
      EXPECT_TRUE(cartilage.parent_registration.is_null());
      EXPECT_NE(starts.find("tibia's linear map"), std::string::npos) << starts;
    }
    EXPECT_TRUE(cartilage.connectivity_kept);
    EXPECT_GT(cartilage.mapped_score.dice, 0.7) << with_bone;
    std::printf("[ cartilage ] with bone %d: mapped Dice %.4f\n", int(with_bone),
                cartilage.mapped_score.dice);
  }
}

// A cartilage on its bone, both fitted to one label interface: excluded from the fitted
// bone's mesh (not its label), the bone repaired again against the cartilage's mesh, then
// separated, the structures overlap less than with label exclusion alone, and stay valid.
TEST(FitKnee, FittedMeshExclusionAndSeparationReduceInterpenetration) {
  const auto& ph = pipeline_phantom();
  auto knee = templates::read_templates(kPipelineTemplates + "/default_right_knee.json");
  ASSERT_TRUE(knee);
  const std::vector<KneeStructure> map = {{"tibia", 6}, {"medial_tibial_cartilage", 2}};
  const auto inside = [](const KneeFitReport& r) {
    std::int64_t n = 0;
    for (const Interpenetration& i : r.interpenetration) n += i.nodes;
    return n;
  };
  KneeFitOptions labels_only;
  labels_only.structure = pipeline_options();
  labels_only.exclude_fitted_meshes = false;
  labels_only.separate = false;
  auto before = fit_knee(*knee, ph.image, map, labels_only);
  ASSERT_TRUE(before) << before.status().message();
  KneeFitOptions o;
  o.structure = pipeline_options();
  auto after = fit_knee(*knee, ph.image, map, o);
  ASSERT_TRUE(after) << after.status().message();
  const KneeFitReport& a = before->report;
  const KneeFitReport& b = after->report;
  std::printf(
      "[ knee ] labels only: %lld nodes inside, max %.3f mm; meshes + separation: %lld, "
      "max %.3f mm (as fitted %.3f mm)\n",
      static_cast<long long>(inside(a)), a.max_penetration_mm, static_cast<long long>(inside(b)),
      b.max_penetration_mm, b.max_penetration_fitted_mm);
  ASSERT_GT(inside(a), 0);  // else the phantom does not exercise it
  EXPECT_LT(inside(b), inside(a));
  EXPECT_LE(b.max_penetration_mm, a.max_penetration_mm + 1e-9);
  EXPECT_LE(b.max_penetration_mm, b.max_penetration_fitted_mm + 1e-9);
  ASSERT_FALSE(b.separation.is_null());
  EXPECT_LE(b.separation.at("inside_after").get<std::int64_t>(),
            b.separation.at("inside_before").get<std::int64_t>());
  EXPECT_TRUE(a.separation.is_null());
  ASSERT_EQ(b.structures.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(b.structures[i].connectivity_kept);
    EXPECT_EQ(b.structures[i].fitted_quality.inverted, 0);
    // The report scores the final mesh.
    auto score = score_against_label(after->mesh, map[i].label, ph.image, map[i].label);
    ASSERT_TRUE(score);
    EXPECT_NEAR(score->dice, b.structures[i].fitted_score.dice, 1e-9);
    EXPECT_GT(b.structures[i].fitted_score.dice, a.structures[i].fitted_score.dice - 0.02);
  }
  EXPECT_EQ(after->mesh.num_cells(), before->mesh.num_cells());
}

TEST(FitKnee, EmptyRequestedLabelIsAnErrorAndAbsentOnesAreSkipped) {
  const auto& ph = pipeline_phantom();
  auto knee = templates::read_templates(kPipelineTemplates + "/default_right_knee.json");
  ASSERT_TRUE(knee);
  KneeFitOptions o;
  o.structure = pipeline_options();
  o.skip_empty = false;
  auto strict = fit_knee(*knee, ph.image, {{"femur", 5}, {"tibia", 60}}, o);
  ASSERT_FALSE(strict);
  EXPECT_EQ(strict.status().code(), ErrorCode::kEmptyLabels);
  o.skip_empty = true;
  auto none = fit_knee(*knee, ph.image, {{"tibia", 60}}, o);
  ASSERT_FALSE(none);
  EXPECT_EQ(none.status().code(), ErrorCode::kEmptyLabels);
}

}  // namespace
}  // namespace voxmesh::fit
