#include <gtest/gtest.h>

#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>

#include "template_test_util_b.h"
#include "util/process.h"
#include "voxmesh/io/mesh_io.h"
#include "voxmesh/quality/metrics.h"
#include "voxmesh/templates/cartilage.h"
#include "voxmesh/templates/layer_mesh.h"
#include "voxmesh/templates/measure.h"
#include "voxmesh/templates/parameters.h"
#include "voxmesh/templates/template.h"
#include "voxmesh/templates/voxelise.h"
#include "voxmesh/validate/conformity.h"

namespace voxmesh::templates {
namespace {

using testing_b::default_json;
using testing_b::templates_dir;

FemoralCartilageParams default_femoral() {
  auto p = parse_femoral_cartilage(default_json("femoral_cartilage"),
                                   {"femoral_cartilage.json", ""}, templates_dir());
  EXPECT_TRUE(p) << p.status().message();
  return *p;
}

TibialCartilageParams default_tibial(const std::string& stem) {
  auto p = parse_tibial_cartilage(default_json(stem), {stem + ".json", ""}, templates_dir());
  EXPECT_TRUE(p) << p.status().message();
  return *p;
}

TEST(FemoralCartilage, InsideIsExactAlongRays) {
  const FemoralCartilageParams p = default_femoral();
  auto shape = make_femoral_cartilage_shape(p);
  const Frame& f = p.bone.frame;
  for (double s1 : {-29.0, -20.0, -5.0, 0.0, 10.0, 25.0}) {
    for (double s2 : {-5.0, 20.0, 60.0, 90.0, 150.0, 210.0}) {
      const bool in = p.in_domain(s1, s2);
      auto rb = p.bone_distance(s1, s2);
      ASSERT_TRUE(rb) << rb.status().message();
      const double t = p.thickness(s1, s2);
      auto at = [&](double rho) {
        return shape->inside(f.to_world(FemoralCartilageParams::local_point(s1, s2, rho)));
      };
      EXPECT_EQ(at(*rb + 0.5 * t), in) << s1 << " " << s2;
      EXPECT_EQ(at(*rb + t - 1e-6), in);
      EXPECT_FALSE(at(*rb + t + 1e-6));
      EXPECT_FALSE(at(*rb - 1e-6));  // in the bone
      // The interface: the bone's inside test flips across rho_b within 1e-9.
      EXPECT_TRUE(
          femur_inside_local(p.bone, FemoralCartilageParams::local_point(s1, s2, *rb - 1e-9)));
      EXPECT_FALSE(
          femur_inside_local(p.bone, FemoralCartilageParams::local_point(s1, s2, *rb + 1e-9)));
    }
  }
  // The notch and outside the domain.
  EXPECT_FALSE(p.in_domain(-4, 90));
  EXPECT_FALSE(p.in_domain(31, 90));
  EXPECT_FALSE(p.in_domain(0, 220));
  EXPECT_TRUE(p.in_domain(-16, 90));  // the notch's edge belongs to the domain
  // Ray coordinates invert local_point.
  const Eigen::Vector3d s =
      FemoralCartilageParams::ray_coordinates(FemoralCartilageParams::local_point(3, 200, 17));
  EXPECT_NEAR(s[0], 3, 1e-12);
  EXPECT_NEAR(s[1], 200, 1e-12);
  EXPECT_NEAR(s[2], 17, 1e-12);
  EXPECT_GE(p.thickness(0, 100), p.thickness_base);
  EXPECT_NEAR(p.thickness(0.5 * (p.s1[0] + p.s1[1]), 0.5 * (p.s2_deg[0] + p.s2_deg[1])),
              p.thickness_base + p.thickness_extra, 1e-12);
}

TEST(TibialCartilage, InsideIsExactAlongRays) {
  for (const char* stem : {"medial_tibial_cartilage", "lateral_tibial_cartilage"}) {
    const TibialCartilageParams p = default_tibial(stem);
    auto shape = make_tibial_cartilage_shape(p);
    const Frame& f = p.bone.frame;
    for (double dx : {-0.9, -0.5, 0.0, 0.3, 0.95}) {
      for (double dy : {-0.3, 0.0, 0.2}) {
        const double x = p.center[0] + dx * p.radii[0], y = p.center[1] + dy * p.radii[1];
        auto zb = p.bone_height(x, y);
        ASSERT_TRUE(zb);
        EXPECT_NEAR(*zb, p.bone.plateau_top(x, y), 1e-9);
        const double t = p.thickness(x, y);
        auto at = [&](double z) { return shape->inside(f.to_world({x, y, z})); };
        EXPECT_TRUE(at(*zb + 0.5 * t));
        EXPECT_TRUE(at(*zb + t - 1e-6));
        EXPECT_FALSE(at(*zb + t + 1e-6));
        EXPECT_FALSE(at(*zb - 1e-6));
      }
    }
    EXPECT_FALSE(shape->inside(f.to_world({p.center[0] + 1.01 * p.radii[0], p.center[1], 0.5})));
    EXPECT_DOUBLE_EQ(p.thickness(p.center[0], p.center[1]), p.thickness_center);
  }
}

void expect_cartilage_error(const nlohmann::json& j, bool femoral, const std::string& fragment,
                            ErrorCode code = ErrorCode::kInvalidArgument) {
  const Status s = femoral ? parse_femoral_cartilage(j, {"c.json", ""}, templates_dir()).status()
                           : parse_tibial_cartilage(j, {"c.json", ""}, templates_dir()).status();
  EXPECT_EQ(s.code(), code) << s.message();
  EXPECT_NE(s.message().find(fragment), std::string::npos) << s.message();
}

TEST(Cartilage, SchemaErrorsNameTheKey) {
  const nlohmann::json fem = default_json("femoral_cartilage");
  {
    auto j = fem;
    j["thickness"]["base"] = 0.2;
    expect_cartilage_error(j, true, "c.json: thickness.base: must be >= 0.5 mm");
  }
  {
    auto j = fem;
    j["thickness"]["extra"] = -1;
    expect_cartilage_error(j, true, "thickness.extra: must be >= 0");
  }
  {
    auto j = fem;
    j["domain"]["s2_deg"] = {-100, 100};
    expect_cartilage_error(j, true, "domain.s2_deg: expected -90 < lo < hi < 270");
  }
  {
    auto j = fem;
    j["domain"]["notch_s1"] = {-40, 0};
    expect_cartilage_error(j, true, "domain.notch_s1: expected s1_lo < lo < hi < s1_hi");
  }
  {
    auto j = fem;
    j["domain"]["notch_s2_deg"] = 300;
    expect_cartilage_error(j, true, "domain.notch_s2_deg: must lie inside s2_deg");
  }
  {
    auto j = fem;
    j["domain"]["s1"] = {-45, 30};
    expect_cartilage_error(j, true, "misses the femur");
  }
  {
    auto j = fem;
    j["bone"] = "no_such_bone.json";
    expect_cartilage_error(j, true, "c.json: bone: the bone template", ErrorCode::kFileNotFound);
  }
  {
    auto j = fem;
    j["bone"] = "proximal_tibia.json";
    expect_cartilage_error(j, true, "is not a \"femur\" template");
  }
  {
    auto j = fem;
    j.erase("domain");
    expect_cartilage_error(j, true, "missing key 'domain'");
  }
  const nlohmann::json tib = default_json("medial_tibial_cartilage");
  {
    auto j = tib;
    j["thickness"]["center"] = 1.0;
    expect_cartilage_error(j, false, "thickness.center: must be >= thickness.rim");
  }
  {
    auto j = tib;
    j["footprint"]["radii"][1] = 0;
    expect_cartilage_error(j, false, "footprint.radii[1]: must be > 0");
  }
  {
    auto j = tib;
    j["footprint"]["center"] = {200, 0};
    expect_cartilage_error(j, false, "misses the tibia");
  }
  {
    auto j = tib;
    j["thickness"]["rim"] = 0.1;
    expect_cartilage_error(j, false, "thickness.rim: must be >= 0.5 mm");
  }
}

TEST(Cartilage, RefusesABoneThatIsNotStarShapedAlongTheRays) {
  // A thin shell in front of the condyles: the anterior rays leave it 1 mm after entering.
  nlohmann::json bone = default_json("distal_femur");
  bone["trochlea"] = {{"center", {0, 30, 0}}, {"radii", {40, 1.0, 40}}};
  bone.erase("groove");
  testutil::TempDir dir;
  testutil::write_file(dir.file("thin.json"), bone.dump());
  nlohmann::json j = default_json("femoral_cartilage");
  j["bone"] = "thin.json";
  const Status s = parse_femoral_cartilage(j, {"c.json", ""}, dir.path()).status();
  EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(s.message().find("the femur is not star-shaped along the ray"), std::string::npos)
      << s.message();
  // Tibia: a second plateau slab hovering above it is not a "solid below its top".
  nlohmann::json tibia = default_json("proximal_tibia");
  tibia["eminence"] = {{"center", {19, 0, 8}}, {"radii", {30, 30, 0.5}}};
  testutil::write_file(dir.file("tibia.json"), tibia.dump());
  nlohmann::json t = default_json("medial_tibial_cartilage");
  t["bone"] = "tibia.json";
  const Status st = parse_tibial_cartilage(t, {"c.json", ""}, dir.path()).status();
  EXPECT_EQ(st.code(), ErrorCode::kInvalidArgument);
  EXPECT_NE(st.message().find("the tibia is not solid below its top"), std::string::npos)
      << st.message();
}

TEST(Cartilage, JsonRoundTrip) {
  const FemoralCartilageParams p = default_femoral();
  nlohmann::json j = femoral_cartilage_to_json(p);
  auto q = parse_femoral_cartilage(j, {"rt.json", ""}, templates_dir());
  ASSERT_TRUE(q) << q.status().message();
  EXPECT_EQ(femoral_cartilage_to_json(*q), j);
  const TibialCartilageParams t = default_tibial("lateral_tibial_cartilage");
  nlohmann::json k = tibial_cartilage_to_json(t);
  auto r = parse_tibial_cartilage(k, {"rt.json", ""}, templates_dir());
  ASSERT_TRUE(r) << r.status().message();
  EXPECT_EQ(tibial_cartilage_to_json(*r), k);
}

struct LayerStats {
  double volume = 0, min_sj_corner = 1, min_sj_gauss = 1;
  std::int64_t cells = 0;
};

LayerStats check_layer_mesh(const mesh::Mesh& m, const std::string& name,
                            const std::function<bool(const Eigen::Vector3d&)>& bone_inside,
                            const std::function<Eigen::Vector3d(std::int64_t)>& ray_dir) {
  LayerStats st;
  st.cells = m.num_cells();
  EXPECT_TRUE(m.check_invariants());
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    std::array<quality::Point, 8> pts;
    for (int i = 0; i < 8; ++i) {
      const double* p = m.point(m.cell_nodes(c)[i]);
      pts[i] = {p[0], p[1], p[2]};
    }
    const auto hm = quality::hex_metrics(pts);
    EXPECT_GT(hm.volume, 0);
    st.volume += hm.volume;
    st.min_sj_corner = std::min(st.min_sj_corner, hm.scaled_jacobian_corner);
    st.min_sj_gauss = std::min(st.min_sj_gauss, hm.scaled_jacobian_gauss);
    if (std::getenv("VOXMESH_DEBUG_B") && hm.scaled_jacobian_corner < 0.5) {
      const auto* pa = m.point_data.find("param");
      const Index n0 = m.cell_nodes(c)[0];
      std::printf("bad cell %lld sj %.3f param %.2f %.2f %.2f\n", static_cast<long long>(c),
                  hm.scaled_jacobian_corner, pa->real[3 * n0], pa->real[3 * n0 + 1],
                  pa->real[3 * n0 + 2]);
    }
  }
  const validate::ConformityReport conf = validate::check_conformity(m);
  EXPECT_TRUE(conf.problems().empty());
  // Surface tags: every boundary face in exactly one face set, nothing else in them.
  std::map<std::array<Index, 4>, int> count;
  const auto& info = mesh::cell_info(mesh::CellType::kHexahedron);
  auto face_key = [&](std::int64_t c, int f) {
    std::array<Index, 4> k;
    for (int i = 0; i < 4; ++i) k[i] = m.cell_nodes(c)[info.faces[f].nodes[i]];
    std::sort(k.begin(), k.end());
    return k;
  };
  for (std::int64_t c = 0; c < m.num_cells(); ++c) {
    for (int f = 0; f < 6; ++f) ++count[face_key(c, f)];
  }
  std::map<std::array<Index, 4>, int> tagged;
  EXPECT_EQ(m.face_sets.size(), 3u);
  for (const auto& fs : m.face_sets) {
    for (const auto& cf : fs.faces) ++tagged[face_key(cf.cell, cf.local)];
  }
  std::int64_t boundary = 0;
  for (const auto& [k, n] : count) {
    if (n == 1) {
      ++boundary;
      EXPECT_EQ(tagged[k], 1);
    }
  }
  EXPECT_EQ(boundary, conf.boundary_faces);
  std::int64_t tagged_total = 0;
  for (const auto& [k, n] : tagged) tagged_total += n;
  EXPECT_EQ(tagged_total, boundary);
  EXPECT_EQ(m.face_sets[0].name, name + "_ARTICULAR");
  EXPECT_EQ(m.face_sets[1].name, name + "_BONE_INTERFACE");
  // Interface nodes on the bone surface: the bone's inside test flips within 1e-6 mm.
  const auto* tags = m.point_data.find("surface_tags");
  const auto* param = m.point_data.find("param");
  EXPECT_NE(tags, nullptr);
  EXPECT_NE(param, nullptr);
  int interface_nodes = 0;
  for (Index n : m.node_sets[1].nodes) {
    EXPECT_TRUE(tags->integer[n] & kCartilageBoneInterface);
    EXPECT_EQ(param->real[3 * n + 2], 0.0);
    const Eigen::Vector3d x(m.point(n));
    const Eigen::Vector3d d = ray_dir(n);
    EXPECT_TRUE(bone_inside(x - 1e-6 * d));
    EXPECT_FALSE(bone_inside(x + 1e-6 * d));
    ++interface_nodes;
  }
  EXPECT_GT(interface_nodes, 0);
  return st;
}

std::function<Eigen::Vector3d(std::int64_t)> femoral_dir(const FemoralCartilageParams& p,
                                                         const mesh::Mesh& m) {
  return [&p, &m](std::int64_t n) {
    const double s2 = m.point_data.find("param")->real[3 * n + 1];
    const Eigen::Vector3d d = FemoralCartilageParams::direction(s2 * M_PI / 180.0);
    return Eigen::Vector3d(p.bone.frame.axes() * d);
  };
}

TEST(LayerMesh, FemoralDefaultMeetsTheTargets) {
  const FemoralCartilageParams p = default_femoral();
  auto m = femoral_cartilage_layer_mesh(p, "femoral_cartilage", 1, {});
  ASSERT_TRUE(m) << m.status().message();
  auto bone = make_femur_shape(p.bone);
  const LayerStats st = check_layer_mesh(
      *m, "FEMORAL_CARTILAGE", [&](const Eigen::Vector3d& w) { return bone->inside(w); },
      femoral_dir(p, *m));
  auto v = femoral_cartilage_volume(p);
  ASSERT_TRUE(v);
  std::printf(
      "femoral cartilage: analytic %.1f mm^3, mesh %.1f (%+.3f%%), %lld hexes, "
      "min SJ corner %.3f Gauss %.3f\n",
      *v, st.volume, 100 * (st.volume / *v - 1), static_cast<long long>(st.cells), st.min_sj_corner,
      st.min_sj_gauss);
  EXPECT_NEAR(st.volume / *v, 1.0, 0.01);
  EXPECT_GE(st.min_sj_corner, 0.5);
  EXPECT_GE(st.min_sj_gauss, 0.5);
}

TEST(LayerMesh, TibialDefaultsMeetTheTargets) {
  for (const char* stem : {"medial_tibial_cartilage", "lateral_tibial_cartilage"}) {
    const TibialCartilageParams p = default_tibial(stem);
    auto m = tibial_cartilage_layer_mesh(p, stem, 2, {});
    ASSERT_TRUE(m) << m.status().message();
    auto bone = make_tibia_shape(p.bone);
    std::string up = stem;
    for (char& c : up) c = static_cast<char>(std::toupper(c));
    const LayerStats st = check_layer_mesh(
        *m, up, [&](const Eigen::Vector3d& w) { return bone->inside(w); },
        [&](std::int64_t) { return p.bone.frame.w; });
    const double v = tibial_cartilage_volume(p);
    std::printf(
        "%s: analytic %.1f mm^3, mesh %.1f (%+.3f%%), %lld hexes, min SJ corner %.3f "
        "Gauss %.3f\n",
        stem, v, st.volume, 100 * (st.volume / v - 1), static_cast<long long>(st.cells),
        st.min_sj_corner, st.min_sj_gauss);
    EXPECT_NEAR(st.volume / v, 1.0, 0.01);
    EXPECT_GE(st.min_sj_corner, 0.5);
    EXPECT_GE(st.min_sj_gauss, 0.5);
  }
}

TEST(LayerMesh, OptionsAndLayers) {
  EXPECT_FALSE((LayerMeshOptions{1.5, 1}.validate()));
  EXPECT_FALSE((LayerMeshOptions{0, 3}.validate()));
  const TibialCartilageParams p = default_tibial("medial_tibial_cartilage");
  auto a = tibial_cartilage_layer_mesh(p, "m", 2, {1.0, 2});
  auto b = tibial_cartilage_layer_mesh(p, "m", 2, {1.0, 4});
  ASSERT_TRUE(a && b);
  EXPECT_EQ(2 * a->num_cells(), b->num_cells());
  // A right-handed (unmirrored) frame gives positive volumes too.
  TibialCartilageParams q = p;
  q.bone.frame.v = -q.bone.frame.v;
  EXPECT_FALSE(q.bone.frame.mirrored());
  auto c = tibial_cartilage_layer_mesh(q, "m", 2, {});
  ASSERT_TRUE(c);
  const validate::ConformityReport conf = validate::check_conformity(*c);
  EXPECT_TRUE(conf.problems().empty());
  for (std::int64_t k = 0; k < c->num_cells(); ++k) {
    std::array<quality::Point, 8> pts;
    for (int i = 0; i < 8; ++i) {
      const double* x = c->point(c->cell_nodes(k)[i]);
      pts[i] = {x[0], x[1], x[2]};
    }
    ASSERT_GT(quality::hex_metrics(pts).min_corner_jacobian, 0);
  }
}

TEST(LayerMesh, PassesMeshcheck) {
  if (!testutil::meshcheck_available()) GTEST_SKIP() << "meshcheck not available";
  testutil::TempDir dir;
  const FemoralCartilageParams p = default_femoral();
  auto m = femoral_cartilage_layer_mesh(p, "femoral_cartilage", 1, {});
  ASSERT_TRUE(m);
  ASSERT_TRUE(io::write_mesh(*m, dir.file("fc.vtu")));
  const auto r = testutil::run_meshcheck(dir.file("fc.vtu"));
  EXPECT_EQ(r.exit_code, 0) << r.out << r.err;
  const TibialCartilageParams t = default_tibial("lateral_tibial_cartilage");
  auto mt = tibial_cartilage_layer_mesh(t, "lateral_tibial_cartilage", 3, {});
  ASSERT_TRUE(mt);
  ASSERT_TRUE(io::write_mesh(*mt, dir.file("ltc.vtu")));
  const auto rt = testutil::run_meshcheck(dir.file("ltc.vtu"));
  EXPECT_EQ(rt.exit_code, 0) << rt.out << rt.err;
}

// The defaults do not overlap each other: sampled on a 0.5 mm grid over the joint region.
TEST(Cartilage, DefaultsDoNotOverlap) {
  std::vector<std::unique_ptr<Shape>> shapes;
  auto fem = default_femoral();
  shapes.push_back(make_femur_shape(fem.bone));
  shapes.push_back(make_femoral_cartilage_shape(fem));
  auto med = default_tibial("medial_tibial_cartilage");
  auto lat = default_tibial("lateral_tibial_cartilage");
  shapes.push_back(make_tibia_shape(med.bone));
  shapes.push_back(make_tibial_cartilage_shape(med));
  shapes.push_back(make_tibial_cartilage_shape(lat));
  std::int64_t overlaps = 0, samples = 0;
  for (double x = -115; x <= -30; x += 0.5) {
    for (double y = -55; y <= 25; y += 0.5) {
      for (double z = -16; z <= 10; z += 0.5) {
        const Eigen::Vector3d w(x, y, z);
        int n = 0;
        for (const auto& s : shapes) n += s->inside(w);
        overlaps += n > 1;
        ++samples;
      }
    }
  }
  EXPECT_EQ(overlaps, 0) << "of " << samples;
}

}  // namespace
}  // namespace voxmesh::templates

namespace voxmesh::templates {
namespace {

// The cartilage volumes four ways: closed form / ray quadrature in the template's own ray
// coordinates, measure_shape (generic quadrature of the inside test), voxel count at 0.25 mm,
// the layer mesh.
TEST(Cartilage, DefaultsVoxeliseWithinOnePercentAtQuarterMillimetre) {
  for (const char* stem :
       {"femoral_cartilage", "medial_tibial_cartilage", "lateral_tibial_cartilage"}) {
    auto ts = read_templates(templates_dir() + "/" + stem + ".json");
    ASSERT_TRUE(ts) << ts.status().message();
    const Template& t = (*ts)[0];
    double analytic = 0;
    mesh::Mesh m;
    if (const auto* f = std::get_if<FemoralCartilageParams>(&t.params)) {
      auto v = femoral_cartilage_volume(*f);
      ASSERT_TRUE(v);
      analytic = *v;
      m = *femoral_cartilage_layer_mesh(*f, t.name, t.label, {});
    } else {
      const auto& p = std::get<TibialCartilageParams>(t.params);
      analytic = tibial_cartilage_volume(p);
      m = *tibial_cartilage_layer_mesh(p, t.name, t.label, {});
    }
    double mesh_volume = 0;
    for (std::int64_t c = 0; c < m.num_cells(); ++c) {
      std::array<quality::Point, 8> pts;
      for (int i = 0; i < 8; ++i) {
        const double* x = m.point(m.cell_nodes(c)[i]);
        pts[i] = {x[0], x[1], x[2]};
      }
      mesh_volume += quality::hex_metrics(pts).volume;
    }
    auto shape = make_shape(t);
    auto q = measure_shape(*shape);
    ASSERT_TRUE(q) << q.status().message();
    VoxeliseOptions o;
    o.voxel_mm = 0.25;
    auto r = voxelise(*ts, o);
    ASSERT_TRUE(r) << r.status().message();
    const double vox = static_cast<double>(r->voxel_counts.at(t.label)) * std::pow(0.25, 3);
    std::printf(
        "[ cartilage ] %s: analytic %.1f, measure_shape %.1f (%+.3f%%), voxelised "
        "0.25 mm %.1f (%+.3f%%), layer mesh %.1f (%+.3f%%) mm^3, %lld hexes\n",
        stem, analytic, q->volume_mm3, 100 * (q->volume_mm3 / analytic - 1), vox,
        100 * (vox / analytic - 1), mesh_volume, 100 * (mesh_volume / analytic - 1),
        static_cast<long long>(m.num_cells()));
    EXPECT_NEAR(q->volume_mm3 / analytic, 1.0, 0.005);
    EXPECT_NEAR(vox / analytic, 1.0, 0.01);
    EXPECT_NEAR(mesh_volume / analytic, 1.0, 0.01);
  }
}

TEST(Cartilage, GenericTemplateApi) {
  auto ts = read_templates(templates_dir() + "/femoral_cartilage.json");
  ASSERT_TRUE(ts) << ts.status().message();
  Template t = (*ts)[0];
  EXPECT_STREQ(template_type_name(t.params), "femoral_cartilage");
  auto sp = shape_parameters(t);
  ASSERT_EQ(sp.size(), 9u);
  EXPECT_EQ(sp[7].key, "thickness.base");
  std::vector<double> values;
  for (const auto& p : sp) values.push_back(p.value);
  values[7] = 0.1;
  const Status bad = set_shape_parameters(&t, values);
  EXPECT_NE(bad.message().find("thickness.base"), std::string::npos) << bad.message();
  // The bone copy moves and scales with the cartilage: the interface still coincides.
  Eigen::Affine3d a = Eigen::Affine3d::Identity();
  a.linear() = 0.9 * Eigen::AngleAxisd(-0.2, Eigen::Vector3d::UnitX()).toRotationMatrix();
  a.translation() = Eigen::Vector3d(1, 2, 3);
  const Template moved = transformed(t, a);
  const auto& p0 = std::get<FemoralCartilageParams>(t.params);
  const auto& p1 = std::get<FemoralCartilageParams>(moved.params);
  EXPECT_NEAR(p1.thickness_base, 0.9 * p0.thickness_base, 1e-12);
  auto r0 = p0.bone_distance(15, 100);
  auto r1 = p1.bone_distance(0.9 * 15, 100);
  ASSERT_TRUE(r0 && r1);
  EXPECT_NEAR(*r1, 0.9 * *r0, 1e-8);
  const Eigen::Vector3d w0 =
      p0.bone.frame.to_world(FemoralCartilageParams::local_point(15, 100, *r0 + 1));
  EXPECT_TRUE(make_shape(t)->inside(w0));
  EXPECT_TRUE(make_shape(moved)->inside(a * w0));
}

}  // namespace
}  // namespace voxmesh::templates
