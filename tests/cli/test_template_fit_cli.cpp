// voxmesh template fit-params: a fit on a small voxelised meniscus (file written, report
// fields), and the exit codes of its errors.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>

#include "util/process.h"
#include "voxmesh/io/image_io.h"

namespace voxmesh {
namespace {

using testutil::run_voxmesh;

constexpr const char* kStart = R"({
  "schema": "voxmesh-template/1", "type": "meniscus", "name": "medial_meniscus",
  "label": 10, "side": "medial", "angle_deg": 260,
  "r_inner": [12, 0, 0], "r_outer": [20, 0, 0], "h_inner": [1, 0, 0], "h_outer": [6, 0, 0],
  "frame": {"origin": [1.5, -1, 0.5], "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
  "provenance": {"method": "test start"}
})";

// A meniscus (Theta 280 degrees, r_inner 11, r_outer 19, h_inner 0.8, h_outer 5.5, in
// the identity frame at the origin) voxelised at 0.5 mm by its definition, label 10.
image::LabelImage meniscus_image() {
  const double voxel = 0.5;
  const Eigen::Vector3d lo(-24, -24, -3);
  auto geometry =
      image::ImageGeometry::axis_aligned({96, 96, 24}, Eigen::Vector3d::Constant(voxel), lo);
  image::LabelImage seg(geometry.value());
  for (std::int64_t k = 0; k < 24; ++k) {
    for (std::int64_t j = 0; j < 96; ++j) {
      for (std::int64_t i = 0; i < 96; ++i) {
        const Eigen::Vector3d x = seg.geometry().index_to_physical(Eigen::Vector3d(
            static_cast<double>(i), static_cast<double>(j), static_cast<double>(k)));
        double t = std::atan2(x.y(), x.x());
        if (t < 0) t += 2 * M_PI;
        const double r = std::hypot(x.x(), x.y());
        if (t > 280 * M_PI / 180 || r < 11 || r > 19 || x.z() < 0) continue;
        if (x.z() <= 0.8 + (r - 11) / 8 * (5.5 - 0.8)) seg.at(i, j, k) = 10;
      }
    }
  }
  return seg;
}

TEST(TemplateFitCli, FitsAndWritesTheTemplateAndReport) {
  testutil::TempDir dir;
  testutil::write_file(dir.file("start.json"), kStart);
  ASSERT_TRUE(io::write_label_image(meniscus_image(), dir.file("seg.nii.gz")));
  const auto r = run_voxmesh({"template", "fit-params", dir.file("start.json"), "--segmentation",
                              dir.file("seg.nii.gz"), "--label", "10", "-o",
                              dir.file("fitted.json"), "--json", dir.file("report.json")});
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.out.find("Dice"), std::string::npos);
  const auto report = nlohmann::json::parse(testutil::read_file(dir.file("report.json")));
  EXPECT_GT(report["dice"].get<double>(), 0.95);
  EXPECT_LT(report["surface_distance_mm"]["rms"].get<double>(), 0.3);
  const auto fitted = nlohmann::json::parse(testutil::read_file(dir.file("fitted.json")));
  EXPECT_EQ(fitted["type"], "meniscus");
  EXPECT_EQ(fitted["name"], "medial_meniscus");
  EXPECT_EQ(fitted["label"], 10);
  EXPECT_NEAR(fitted["angle_deg"].get<double>(), 280, 3);
  EXPECT_NEAR(fitted["r_outer"][0].get<double>(), 19, 0.5);
  EXPECT_EQ(fitted["provenance"]["label"], 10);
  EXPECT_GT(fitted["provenance"]["dice"].get<double>(), 0.95);
  EXPECT_TRUE(fitted["provenance"].contains("date"));
  EXPECT_TRUE(fitted["provenance"].contains("image"));
  // The fitted file is a valid template: a second fit starts from it.
  const auto again =
      run_voxmesh({"template", "fit-params", dir.file("fitted.json"), "--segmentation",
                   dir.file("seg.nii.gz"), "--label", "10", "-o", dir.file("again.json")});
  EXPECT_EQ(again.exit_code, 0) << again.err;
}

TEST(TemplateFitCli, ErrorsHaveTheirExitCodes) {
  testutil::TempDir dir;
  testutil::write_file(dir.file("start.json"), kStart);
  ASSERT_TRUE(io::write_label_image(meniscus_image(), dir.file("seg.nii.gz")));
  const auto fit = [&](std::vector<std::string> extra) {
    std::vector<std::string> args = {
        "template",          "fit-params",           dir.file("start.json"),
        "--segmentation",    dir.file("seg.nii.gz"), "-o",
        dir.file("out.json")};
    args.insert(args.end(), extra.begin(), extra.end());
    return run_voxmesh(args);
  };
  // A label the segmentation does not hold: invalid input.
  auto r = fit({"--label", "9"});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("label 9"), std::string::npos) << r.err;
  // Bad options: usage.
  EXPECT_EQ(fit({"--label", "10", "--pose", "affine"}).exit_code, 2);
  EXPECT_EQ(fit({"--label", "10", "--max-iterations", "0"}).exit_code, 2);
  EXPECT_EQ(fit({"--label", "0"}).exit_code, 2);
  EXPECT_EQ(fit({"--label", "10", "--loss-scale", "-1"}).exit_code, 2);
  EXPECT_EQ(fit({}).exit_code, 2);  // --label missing
  // A missing template or segmentation: invalid input.
  EXPECT_EQ(run_voxmesh({"template", "fit-params", dir.file("none.json"), "--segmentation",
                         dir.file("seg.nii.gz"), "--label", "10", "-o", dir.file("out.json")})
                .exit_code,
            3);
  EXPECT_EQ(run_voxmesh({"template", "fit-params", dir.file("start.json"), "--segmentation",
                         dir.file("none.nii.gz"), "--label", "10", "-o", dir.file("out.json")})
                .exit_code,
            3);
  // A knee file lists several templates: invalid input.
  testutil::write_file(dir.file("knee.json"),
                       R"({"schema": "voxmesh-template/1", "type": "knee", "name": "k",
                           "templates": ["start.json", "other.json"]})");
  std::string other = kStart;
  other.replace(other.find("medial_meniscus"), 15, "other_meniscus");
  other.replace(other.find("\"label\": 10"), 11, "\"label\": 11");
  testutil::write_file(dir.file("other.json"), other);
  r = run_voxmesh({"template", "fit-params", dir.file("knee.json"), "--segmentation",
                   dir.file("seg.nii.gz"), "--label", "10", "-o", dir.file("out.json")});
  EXPECT_EQ(r.exit_code, 3) << r.err;
  EXPECT_NE(r.err.find("one template"), std::string::npos) << r.err;
  EXPECT_FALSE(std::ifstream(dir.file("out.json")).good());
}

}  // namespace
}  // namespace voxmesh
