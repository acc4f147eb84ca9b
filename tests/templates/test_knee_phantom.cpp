// The synthetic knee (knee_phantom.h) and its deformation (deformation.h): the proven
// bounds hold on sampled Jacobians, the inverse is accurate, the phantom is deterministic
// per seed, never overlaps, carries exactly the template labels, a left knee mirrors the
// right one, and the truth JSON reproduces the image.
#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <set>

#include "util/process.h"
#include "voxmesh/image/label_image.h"
#include "voxmesh/templates/bones.h"
#include "voxmesh/templates/cartilage.h"
#include "voxmesh/templates/deformation.h"
#include "voxmesh/templates/knee_phantom.h"
#include "voxmesh/templates/template.h"

namespace voxmesh::templates {
namespace {

namespace fs = std::filesystem;

const std::string kTemplatesDir = std::string(VOXMESH_TEST_DATA) + "/../../templates";

// ---- deformation ------------------------------------------------------------------------

TEST(Rng, Mt19937_64IsTheStandardsSequenceAndUniformIsInUnitInterval) {
  // C++ [rand.predef]: the 10000th output of a default-constructed mt19937_64.
  std::mt19937_64 r;
  r.discard(9999);
  EXPECT_EQ(r(), 9981545732273789042ULL);
  std::mt19937_64 a(7), b(7);
  for (int i = 0; i < 1000; ++i) {
    const double u = rng_uniform(a);
    EXPECT_GE(u, 0);
    EXPECT_LT(u, 1);
    EXPECT_EQ(u, rng_uniform(b));
    EXPECT_NEAR(rng_unit_vector(a).norm(), 1, 1e-12);
    rng_unit_vector(b);
  }
}

Box knee_box() { return {Eigen::Vector3d(-130, -70, -80), Eigen::Vector3d(-20, 40, 80)}; }

TEST(Deformation, SampledJacobiansRespectTheProvenBounds) {
  for (std::uint64_t seed : {1, 2, 3}) {
    DeformationOptions o;
    std::mt19937_64 rng(seed);
    auto d = make_random_deformation(o, knee_box(), rng);
    ASSERT_TRUE(d) << d.status().message();
    EXPECT_LE(d->gradient_bound(), o.gradient_bound + 1e-12);
    EXPECT_LE(d->displacement_bound(), o.max_displacement_mm + 1e-12);
    // One of the two bounds is reached (the amplitudes are scaled to the tighter one).
    EXPECT_TRUE(std::abs(d->gradient_bound() - o.gradient_bound) < 1e-9 ||
                std::abs(d->displacement_bound() - o.max_displacement_mm) < 1e-9);
    std::mt19937_64 pick(seed + 100);
    double max_grad = 0, max_disp = 0, min_det = 10;
    for (int i = 0; i < 20000; ++i) {
      Eigen::Vector3d x;
      for (int k = 0; k < 3; ++k) {
        x[k] = rng_uniform(pick, knee_box().lo[k] - 40, knee_box().hi[k] + 40);
      }
      const Eigen::Matrix3d g = d->gradient(x);
      // The analytic gradient against central differences.
      for (int k = 0; k < 3; ++k) {
        const Eigen::Vector3d h = Eigen::Vector3d::Unit(k) * 1e-4;
        const Eigen::Vector3d fd = (d->displacement(x + h) - d->displacement(x - h)) / 2e-4;
        ASSERT_LT((fd - g.col(k)).norm(), 1e-7);
      }
      max_grad = std::max(max_grad, Eigen::JacobiSVD<Eigen::Matrix3d>(g).singularValues()[0]);
      max_disp = std::max(max_disp, d->displacement(x).norm());
      min_det = std::min(min_det, (Eigen::Matrix3d::Identity() + g).determinant());
    }
    EXPECT_LE(max_grad, d->gradient_bound());
    EXPECT_LE(max_disp, d->displacement_bound());
    EXPECT_GE(min_det, std::pow(1 - d->gradient_bound(), 3));
    EXPECT_GT(max_disp, 0.2);  // not the identity
  }
}

TEST(Deformation, InverseIsAccurateTo1e9Mm) {
  DeformationOptions o;
  o.max_displacement_mm = 8;  // the gradient bound 0.3 binds: the slowest convergence
  std::mt19937_64 rng(5);
  auto d = make_random_deformation(o, knee_box(), rng);
  ASSERT_TRUE(d);
  std::mt19937_64 pick(9);
  for (int i = 0; i < 2000; ++i) {
    Eigen::Vector3d x;
    for (int k = 0; k < 3; ++k) x[k] = rng_uniform(pick, knee_box().lo[k], knee_box().hi[k]);
    const Eigen::Vector3d y = d->to_template(x);
    auto back = d->to_phantom(y);
    ASSERT_TRUE(back);
    EXPECT_LT((*back - x).norm(), 1e-9);
    EXPECT_LT((d->to_template(*back) - y).norm(), 1e-9);
  }
}

TEST(Deformation, MirroredFieldIsTheFieldSeenThroughTheMirror) {
  std::mt19937_64 rng(3);
  auto d = make_random_deformation({}, knee_box(), rng);
  ASSERT_TRUE(d);
  const Eigen::Vector3d n = Eigen::Vector3d(1, 0.2, -0.1).normalized();
  const Eigen::Matrix3d r = Eigen::Matrix3d::Identity() - 2 * n * n.transpose();
  const Eigen::Vector3d c(-70, -10, 0);
  const Eigen::Vector3d t = c - r * c;
  const Deformation m = d->transformed(r, t);
  EXPECT_NEAR(m.gradient_bound(), d->gradient_bound(), 1e-12);
  for (const Eigen::Vector3d& x : {Eigen::Vector3d(-60, 0, 10), Eigen::Vector3d(-90, -20, -30)}) {
    const Eigen::Vector3d xm = r.transpose() * (x - t);  // m^-1(x)
    const Eigen::Vector3d expected = r * d->to_template(xm) + t;
    EXPECT_LT((m.to_template(x) - expected).norm(), 1e-12);
  }
}

TEST(Deformation, JsonRoundTripAndErrors) {
  std::mt19937_64 rng(4);
  auto d = make_random_deformation({}, knee_box(), rng);
  ASSERT_TRUE(d);
  auto back = Deformation::from_json(nlohmann::json::parse(d->to_json().dump()));
  ASSERT_TRUE(back) << back.status().message();
  const Eigen::Vector3d x(-75, -10, 3);
  EXPECT_EQ(back->displacement(x), d->displacement(x));
  EXPECT_FALSE(Deformation::from_json(nlohmann::json::object()));
  auto j = d->to_json();
  j["terms"][0]["width"] = -1;
  auto bad = Deformation::from_json(j);
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.status().message().find("width"), std::string::npos);
}

TEST(Deformation, OptionsAreValidated) {
  DeformationOptions o;
  EXPECT_TRUE(o.validate());
  o.gradient_bound = 1.0;
  EXPECT_FALSE(o.validate());
  o = {};
  o.max_displacement_mm = -1;
  EXPECT_FALSE(o.validate());
  o = {};
  o.min_width_mm = 0;
  EXPECT_FALSE(o.validate());
  o = {};
  o.count = 0;  // the identity is allowed
  std::mt19937_64 rng(1);
  auto d = make_random_deformation(o, knee_box(), rng);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->displacement(Eigen::Vector3d(1, 2, 3)), Eigen::Vector3d::Zero());
}

// ---- the phantom ------------------------------------------------------------------------

bool full_knee_available() { return fs::exists(kTemplatesDir + "/default_right_knee.json"); }

// A knee file with the two default menisci only (inline), in `dir`.
std::string menisci_knee(const testutil::TempDir& dir) {
  nlohmann::json list = nlohmann::json::array();
  for (const char* f : {"medial_meniscus.json", "lateral_meniscus.json"}) {
    auto t = read_templates(kTemplatesDir + "/" + f);
    EXPECT_TRUE(t) << t.status().message();
    if (t) list.push_back(template_to_json(t->front()));
  }
  const nlohmann::json knee = {
      {"schema", kTemplateSchema}, {"type", "knee"}, {"name", "menisci"}, {"templates", list}};
  const std::string path = dir.file("menisci.json");
  testutil::write_file(path, knee.dump(2));
  return path;
}

KneePhantomOptions options_for(const std::string& templates, std::uint64_t seed, double voxel) {
  KneePhantomOptions o;
  o.templates = templates;
  o.seed = seed;
  o.voxel_mm = voxel;
  return o;
}

// Centroid (world) of a label.
Eigen::Vector3d centroid(const image::LabelImage& im, Label label) {
  Eigen::Vector3d sum = Eigen::Vector3d::Zero();
  std::int64_t n = 0;
  for (std::int64_t k = 0; k < im.size()[2]; ++k) {
    for (std::int64_t j = 0; j < im.size()[1]; ++j) {
      for (std::int64_t i = 0; i < im.size()[0]; ++i) {
        if (im.at(i, j, k) != label) continue;
        sum += im.geometry().index_to_physical(Eigen::Vector3d(double(i), double(j), double(k)));
        ++n;
      }
    }
  }
  return n ? Eigen::Vector3d(sum / double(n)) : Eigen::Vector3d::Zero();
}

std::set<Label> labels_of(const image::LabelImage& im) {
  std::set<Label> s;
  for (const auto& [l, n] : image::label_counts(im)) {
    if (l != 0 && n > 0) s.insert(l);
  }
  return s;
}

class KneePhantomTest : public testing::TestWithParam<bool> {
 protected:
  // The knee file: the two menisci (false) or the full default knee (true).
  std::string knee() {
    if (!GetParam()) return menisci_knee(dir_);
    return kTemplatesDir;
  }
  void SetUp() override {
    if (GetParam() && !full_knee_available()) GTEST_SKIP() << "no default_right_knee.json yet";
  }
  double voxel() const { return GetParam() ? 1.0 : 0.5; }
  testutil::TempDir dir_;
};

TEST_P(KneePhantomTest, DeterministicPerSeed) {
  const std::string k = knee();
  auto a = make_knee_phantom(options_for(k, 3, voxel()));
  ASSERT_TRUE(a) << a.status().message();
  auto b = make_knee_phantom(options_for(k, 3, voxel()));
  ASSERT_TRUE(b);
  EXPECT_EQ(a->image.labels(), b->image.labels());
  EXPECT_EQ(a->image.size(), b->image.size());
  EXPECT_EQ(a->truth.dump(), b->truth.dump());
  auto c = make_knee_phantom(options_for(k, 4, voxel()));
  ASSERT_TRUE(c);
  EXPECT_NE(a->truth.dump(), c->truth.dump());
  EXPECT_TRUE(a->image.size() != c->image.size() || a->image.labels() != c->image.labels());
}

TEST_P(KneePhantomTest, NoOverlapsExactLabelsAndTruthReproducesTheImage) {
  const std::string k = knee();
  auto ph = make_knee_phantom(options_for(k, 1, voxel()));
  ASSERT_TRUE(ph) << ph.status().message();
  EXPECT_EQ(ph->overlap_voxels, 0);
  EXPECT_TRUE(ph->overlaps.empty());
  EXPECT_EQ(ph->truth["overlap"]["voxels"].get<std::int64_t>(), 0);

  // Labels: exactly the templates' labels, all within the pymskt layout.
  std::set<Label> expected;
  for (const auto& t : ph->posed) expected.insert(t.label);
  EXPECT_EQ(labels_of(ph->image), expected);
  for (Label l : expected) EXPECT_TRUE(knee_label_layout().count(l)) << l;
  if (GetParam()) {
    EXPECT_EQ(expected, (std::set<Label>{1, 2, 3, 5, 6, 9, 10}));
    // Each cartilage sits on the perturbed, seated, posed bone itself (its copy follows).
    for (const auto* knee : {&ph->assembled, &ph->posed}) {
      const FemurParams* femur = nullptr;
      const TibiaParams* tibia = nullptr;
      for (const auto& t : *knee) {
        if (!femur) femur = std::get_if<FemurParams>(&t.params);
        if (!tibia) tibia = std::get_if<TibiaParams>(&t.params);
      }
      ASSERT_TRUE(femur && tibia);
      int cartilages = 0;
      for (const auto& t : *knee) {
        if (const auto* c = std::get_if<FemoralCartilageParams>(&t.params)) {
          EXPECT_EQ(femur_to_json(c->bone), femur_to_json(*femur));
          ++cartilages;
        }
        if (const auto* c = std::get_if<TibialCartilageParams>(&t.params)) {
          EXPECT_EQ(tibia_to_json(c->bone), tibia_to_json(*tibia));
          ++cartilages;
        }
      }
      EXPECT_EQ(cartilages, 3);
    }
  }

  // The truth alone (templates + deformation from the JSON) gives the same labels, and
  // no sample is inside two of its solids (an independent count on every 3rd voxel).
  const nlohmann::json truth = nlohmann::json::parse(ph->truth.dump());
  auto def = Deformation::from_json(truth["deformation"]);
  ASSERT_TRUE(def);
  std::vector<std::unique_ptr<Shape>> shapes;
  std::vector<Label> labels;
  auto posed = truth_templates(truth);
  ASSERT_TRUE(posed) << posed.status().message();
  ASSERT_EQ(posed->size(), ph->posed.size());
  for (const auto& t : *posed) {
    shapes.push_back(make_shape(t));
    labels.push_back(t.label);
  }
  auto assembled = truth_templates(truth, "assembled_templates");
  ASSERT_TRUE(assembled) << assembled.status().message();
  const auto& im = ph->image;
  std::int64_t checked = 0, multiple = 0;
  for (std::int64_t f = 0; f < im.num_voxels(); f += 3) {
    const std::int64_t i = f % im.size()[0], j = (f / im.size()[0]) % im.size()[1],
                       kk = f / (im.size()[0] * im.size()[1]);
    const Eigen::Vector3d y = def->to_template(
        im.geometry().index_to_physical(Eigen::Vector3d(double(i), double(j), double(kk))));
    Label got = 0;
    int hits = 0;
    for (std::size_t s = 0; s < shapes.size(); ++s) {
      if (shapes[s]->inside(y)) {
        if (!hits) got = labels[s];
        ++hits;
      }
    }
    multiple += hits > 1;
    ASSERT_EQ(got, im.labels()[f]) << "voxel " << i << " " << j << " " << kk;
    ++checked;
  }
  EXPECT_EQ(multiple, 0);
  EXPECT_GT(checked, 1000);

  // Volumes in the truth match the image.
  for (const auto& [l, n] : ph->voxel_counts) {
    EXPECT_DOUBLE_EQ(truth["volumes_mm3"][std::to_string(l)].get<double>(),
                     double(n) * im.geometry().voxel_volume());
  }
}

TEST_P(KneePhantomTest, LeftIsTheMirrorOfRight) {
  const std::string k = knee();
  auto o = options_for(k, 2, voxel());
  auto right = make_knee_phantom(o);
  ASSERT_TRUE(right) << right.status().message();
  o.side = KneePhantomOptions::Side::kLeft;
  auto left = make_knee_phantom(o);
  ASSERT_TRUE(left) << left.status().message();
  EXPECT_EQ(left->overlap_voxels, 0);
  EXPECT_LT(left->pose.linear().determinant(), 0);
  EXPECT_GT(right->pose.linear().determinant(), 0);
  ASSERT_EQ(labels_of(left->image), labels_of(right->image));
  for (const auto& [l, n] : right->voxel_counts) {
    const double nl = double(left->voxel_counts.at(l));
    // Voxelisation noise: a few % for the thinnest structures (2 mm plates at 1 mm).
    EXPECT_NEAR(nl / double(n), 1.0, 0.08) << "label " << l;
  }
  // Exactly: the left label function is the right one seen through the world mirror
  // m = left pose * right pose^-1, at random points (not voxel centres).
  const Eigen::Affine3d m = left->pose * right->pose.inverse();
  EXPECT_NEAR(m.linear().determinant(), -1, 1e-12);
  auto label_at = [](const KneePhantom& ph, const Eigen::Vector3d& x) {
    const Eigen::Vector3d y = ph.deformation.to_template(x);
    for (const auto& t : ph.posed) {
      if (make_shape(t)->inside(y)) return t.label;
    }
    return Label(0);
  };
  const auto& g = right->image.geometry();
  std::mt19937_64 pick(12);
  int inside = 0;
  for (int i = 0; i < 3000; ++i) {
    Eigen::Vector3d idx;
    for (int a = 0; a < 3; ++a) idx[a] = rng_uniform(pick, 0, double(g.size()[a] - 1));
    const Eigen::Vector3d x = g.index_to_physical(idx);
    const Label lr = label_at(*right, x);
    inside += lr != 0;
    ASSERT_EQ(lr, label_at(*left, m * x)) << "at " << x.transpose();
  }
  EXPECT_GT(inside, 100);
  // Medial (10) is +x of lateral (9) in the right knee (LPS), -x in the left one.
  const double right_dx = centroid(right->image, 10).x() - centroid(right->image, 9).x();
  const double left_dx = centroid(left->image, 10).x() - centroid(left->image, 9).x();
  EXPECT_GT(right_dx, 20);
  EXPECT_LT(left_dx, -20);
  // The mirror plane is the sagittal plane: the distance between the menisci is kept.
  const double dr = (centroid(right->image, 10) - centroid(right->image, 9)).norm();
  const double dl = (centroid(left->image, 10) - centroid(left->image, 9)).norm();
  EXPECT_NEAR(dr, dl, 1.0);
}

INSTANTIATE_TEST_SUITE_P(Knee, KneePhantomTest, testing::Values(false, true),
                         [](const auto& info) { return info.param ? "FullKnee" : "MenisciOnly"; });

TEST(KneePhantom, PerturbationStaysInRangeAndPoseIsBounded) {
  testutil::TempDir dir;
  const std::string k = menisci_knee(dir);
  auto ph = make_knee_phantom(options_for(k, 11, 1.0));
  ASSERT_TRUE(ph) << ph.status().message();
  for (const auto& entry : ph->truth["perturbation"]) {
    ASSERT_TRUE(entry.contains("parameters")) << entry.dump();
    for (const auto& p : entry["parameters"]) {
      const double d = p["default"].get<double>(), v = p["value"].get<double>();
      if (p["key"].get<std::string>().find("deg") != std::string::npos) {
        EXPECT_LE(std::abs(v - d), 5 + 1e-9) << p.dump();
      } else {
        EXPECT_LE(std::abs(v - d), 0.1 * std::abs(d) + 1e-9) << p.dump();
      }
    }
  }
  const double angle = ph->truth["pose"]["rotation_deg"].get<double>();
  EXPECT_GE(angle, 0);
  EXPECT_LE(angle, 15);
  const auto t = ph->truth["pose"]["translation"];
  EXPECT_LE(Eigen::Vector3d(t[0].get<double>(), t[1].get<double>(), t[2].get<double>()).norm(),
            10 + 1e-9);
  EXPECT_NEAR(Eigen::Matrix3d(ph->pose.linear()).determinant(), 1, 1e-12);
}

TEST(KneePhantom, ErrorsAreClear) {
  KneePhantomOptions o;
  auto r = make_knee_phantom(o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument);
  o.templates = "/nonexistent/knee.json";
  r = make_knee_phantom(o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kFileNotFound);
  testutil::TempDir dir;
  o = options_for(menisci_knee(dir), 1, 0.5);
  o.voxel_mm = 0;
  r = make_knee_phantom(o);
  ASSERT_FALSE(r);
  EXPECT_NE(r.status().message().find("voxel"), std::string::npos);
  o.voxel_mm = 0.01;
  r = make_knee_phantom(o);
  ASSERT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kTooLarge);
  EXPECT_NE(r.status().message().find("voxels"), std::string::npos);
}

}  // namespace
}  // namespace voxmesh::templates
