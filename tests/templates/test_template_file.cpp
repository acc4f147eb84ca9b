// Template files: every schema error has its own message naming file and key; knee files;
// the JSON round trip.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "voxmesh/templates/template.h"

namespace voxmesh::templates {
namespace {

namespace fs = std::filesystem;

nlohmann::json meniscus_json() {
  return nlohmann::json::parse(R"({
    "schema": "voxmesh-template/1", "type": "meniscus", "name": "medial_meniscus",
    "label": 10, "side": "medial", "angle_deg": 260,
    "r_inner": [12, 0.5, -0.05], "r_outer": [21, 0.8, -0.1],
    "h_inner": [0.5, 0, 0], "h_outer": [6, -0.2, 0.02],
    "frame": {"origin": [-50, -4, -6.5], "axes": [[1, 0, 0], [0, 1, 0], [0, 0, 1]]},
    "provenance": {"method": "test"}
  })");
}

class TemplateFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("voxmesh_tpl_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
            "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const char* text) { return write_text(name, text); }
  std::string write_text(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  std::string write(const std::string& name, const nlohmann::json& j) {
    return write_text(name, j.dump(2));
  }
  // The error message of reading `j` as a template file.
  std::string error_of(const nlohmann::json& j) {
    auto r = read_templates(write("t.json", j));
    EXPECT_FALSE(r.is_ok());
    if (r.is_ok()) return "";
    EXPECT_EQ(r.status().code(), ErrorCode::kInvalidArgument) << r.status().message();
    return r.status().message();
  }
  fs::path dir_;
};

#define EXPECT_HAS(message, part) \
  EXPECT_NE((message).find(part), std::string::npos) << "message: " << (message)

TEST_F(TemplateFileTest, ValidMeniscusReads) {
  auto r = read_templates(write("m.json", meniscus_json()));
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  ASSERT_EQ(r->size(), 1u);
  const Template& t = (*r)[0];
  EXPECT_EQ(t.name, "medial_meniscus");
  EXPECT_EQ(t.label, 10);
  EXPECT_STREQ(template_type_name(t.params), "meniscus");
  const auto& m = std::get<MeniscusParams>(t.params);
  EXPECT_EQ(m.side, MeniscusParams::Side::kMedial);
  EXPECT_EQ(m.angle_deg, 260);
  EXPECT_EQ(m.h_outer[2], 0.02);
  EXPECT_EQ(m.frame.origin.z(), -6.5);
  EXPECT_EQ(t.provenance["method"], "test");
  EXPECT_NE(t.source_path.find("m.json"), std::string::npos);
}

TEST_F(TemplateFileTest, MissingSchemaGivesExpectedValue) {
  auto j = meniscus_json();
  j.erase("schema");
  const std::string m = error_of(j);
  EXPECT_HAS(m, "t.json: ");
  EXPECT_HAS(m, "missing key 'schema'");
  EXPECT_HAS(m, "voxmesh-template/1");
}

TEST_F(TemplateFileTest, WrongSchemaGivesExpectedValue) {
  auto j = meniscus_json();
  j["schema"] = "voxmesh-template/2";
  const std::string m = error_of(j);
  EXPECT_HAS(m, "schema: expected \"voxmesh-template/1\", got \"voxmesh-template/2\"");
}

TEST_F(TemplateFileTest, UnknownTypeListsKnownTypes) {
  auto j = meniscus_json();
  j["type"] = "menisucs";
  const std::string m = error_of(j);
  EXPECT_HAS(m, "type: unknown template type \"menisucs\"");
  EXPECT_HAS(m, "\"meniscus\"");
  EXPECT_HAS(m, "\"knee\"");
}

TEST_F(TemplateFileTest, MissingKey) {
  auto j = meniscus_json();
  j.erase("h_outer");
  EXPECT_HAS(error_of(j), "missing key 'h_outer'");
}

TEST_F(TemplateFileTest, WrongValueTypes) {
  auto j = meniscus_json();
  j["angle_deg"] = "260";
  EXPECT_HAS(error_of(j), "angle_deg: expected a number, got a string");
  j = meniscus_json();
  j["r_inner"] = {12, 0.5};
  EXPECT_HAS(error_of(j), "r_inner: expected an array of 3 numbers, got an array of 2 values");
  j = meniscus_json();
  j["r_outer"][1] = nullptr;
  EXPECT_HAS(error_of(j), "r_outer[1]: expected a number, got null");
  j = meniscus_json();
  j["side"] = "middle";
  EXPECT_HAS(error_of(j), "side: expected \"medial\" or \"lateral\"");
  j = meniscus_json();
  j["name"] = 3;
  EXPECT_HAS(error_of(j), "name: expected a string, got a number");
}

TEST_F(TemplateFileTest, LabelRange) {
  auto j = meniscus_json();
  j["label"] = 0;
  EXPECT_HAS(error_of(j), "label: expected a label in 1..65535, got 0");
  j["label"] = 70000;
  EXPECT_HAS(error_of(j), "label: expected a label in 1..65535, got 70000");
  j["label"] = 2.5;
  EXPECT_HAS(error_of(j), "label: expected an integer");
}

TEST_F(TemplateFileTest, UnknownKeyIsATypo) {
  auto j = meniscus_json();
  j["r_iner"] = {1, 2, 3};
  EXPECT_HAS(error_of(j), "unknown key 'r_iner'");
  j = meniscus_json();
  j["_note"] = "kept";  // underscore keys are comments
  EXPECT_TRUE(read_templates(write("ok.json", j)).is_ok());
}

TEST_F(TemplateFileTest, DegenerateShapeNamesKeyAndAngle) {
  auto j = meniscus_json();
  j["r_inner"] = {12, 3, 0};  // meets r_outer = 21 + 0.8 t - 0.1 t^2 before 260 deg
  const std::string m = error_of(j);
  EXPECT_HAS(m, "degenerate meniscus");
  EXPECT_HAS(m, "r_inner >= r_outer");
  EXPECT_HAS(m, "deg)");
  j = meniscus_json();
  j["angle_deg"] = 400;
  EXPECT_HAS(error_of(j), "angle_deg: Theta must satisfy 0 < Theta <= 360");
}

TEST_F(TemplateFileTest, BadFrame) {
  auto j = meniscus_json();
  j["frame"]["axes"][1] = {0.5, 1, 0};
  const std::string m = error_of(j);
  EXPECT_HAS(m, "frame");
  EXPECT_HAS(m, "not a unit vector");
  j = meniscus_json();
  j["frame"].erase("origin");
  EXPECT_HAS(error_of(j), "frame: missing key 'origin'");
}

TEST_F(TemplateFileTest, NotAnObjectAndBadProvenance) {
  auto r = read_templates(write("arr.json", "[1, 2]"));
  ASSERT_FALSE(r.is_ok());
  EXPECT_HAS(r.status().message(), "expected a template object, got an array");
  auto j = meniscus_json();
  j["provenance"] = "from somewhere";
  EXPECT_HAS(error_of(j), "provenance: expected an object, got a string");
  nlohmann::json knee = {
      {"schema", kTemplateSchema}, {"type", "knee"}, {"name", "k"}, {"templates", {42}}};
  EXPECT_HAS(error_of(knee), "templates[0]: expected a template file path or object, got a number");
  knee["templates"] = {nlohmann::json{{"type", "meniscus"}}};
  EXPECT_HAS(error_of(knee), "templates[0]: missing key 'name'");
}

TEST_F(TemplateFileTest, BadJsonSyntaxGivesLine) {
  auto r = read_templates(write("bad.json",
                                "{\n  \"schema\": \"voxmesh-template/1\",\n  \"type\" "
                                "\"meniscus\"\n}\n"));
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kCorruptFile);
  EXPECT_HAS(r.status().message(), "not valid JSON at line 3");
}

TEST_F(TemplateFileTest, MissingFile) {
  auto r = read_templates((dir_ / "nope.json").string());
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kFileNotFound);
  EXPECT_HAS(r.status().message(), "nope.json");
}

TEST_F(TemplateFileTest, KneeFileWithPathsAndInlineEntries) {
  write("medial.json", meniscus_json());
  auto lateral = meniscus_json();
  lateral["name"] = "lateral_meniscus";
  lateral["label"] = 9;
  lateral["side"] = "lateral";
  lateral.erase("schema");  // inline entries share the knee file's schema
  nlohmann::json knee = {{"schema", kTemplateSchema},
                         {"type", "knee"},
                         {"name", "k"},
                         {"templates", {"medial.json", lateral}}};
  auto r = read_templates(write("knee.json", knee));
  ASSERT_TRUE(r.is_ok()) << r.status().message();
  ASSERT_EQ(r->size(), 2u);
  EXPECT_EQ((*r)[0].label, 10);
  EXPECT_EQ((*r)[1].name, "lateral_meniscus");
}

TEST_F(TemplateFileTest, KneeFileDuplicatesAndNesting) {
  write("medial.json", meniscus_json());
  nlohmann::json knee = {{"schema", kTemplateSchema},
                         {"type", "knee"},
                         {"name", "k"},
                         {"templates", {"medial.json", "medial.json"}}};
  auto r = read_templates(write("knee.json", knee));
  ASSERT_FALSE(r.is_ok());
  EXPECT_HAS(r.status().message(), "templates[1]: duplicate template name 'medial_meniscus'");
  auto other = meniscus_json();
  other["name"] = "other";
  write("other.json", other);
  knee["templates"] = {"medial.json", "other.json"};
  r = read_templates(write("knee.json", knee));
  ASSERT_FALSE(r.is_ok());
  EXPECT_HAS(r.status().message(), "duplicate label 10");
  knee["templates"] = {"medial.json", "knee.json"};
  r = read_templates(write("knee.json", knee));
  ASSERT_FALSE(r.is_ok());
  EXPECT_HAS(r.status().message(), "cannot list another knee file");
  knee["templates"] = {"medial.json", "missing.json"};
  r = read_templates(write("knee.json", knee));
  ASSERT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kFileNotFound);
  EXPECT_HAS(r.status().message(), "templates[1]: ");
  knee["templates"] = nlohmann::json::array();
  EXPECT_HAS(error_of(knee), "templates: expected a non-empty array");
}

TEST_F(TemplateFileTest, JsonRoundTrip) {
  auto r = read_templates(write("m.json", meniscus_json()));
  ASSERT_TRUE(r.is_ok());
  const nlohmann::json out = template_to_json((*r)[0]);
  EXPECT_EQ(out, meniscus_json());
  auto back = parse_template(out, {"", ""}, "");
  ASSERT_TRUE(back.is_ok()) << back.status().message();
  EXPECT_EQ(template_to_json(*back), out);
  // Through a file, with a mirrored frame and awkward doubles.
  auto j = meniscus_json();
  j["frame"]["axes"] = {{0.6, 0.8, 0}, {-0.8, 0.6, 0}, {0, 0, -1}};
  j["r_inner"][1] = 0.1 + 0.2;
  auto t = read_templates(write("a.json", j));
  ASSERT_TRUE(t.is_ok()) << t.status().message();
  auto t2 = read_templates(write_text("b.json", template_to_json((*t)[0]).dump()));
  ASSERT_TRUE(t2.is_ok());
  EXPECT_EQ(template_to_json((*t2)[0]), template_to_json((*t)[0]));
  EXPECT_TRUE(std::get<MeniscusParams>((*t2)[0].params).frame.mirrored());
}

}  // namespace
}  // namespace voxmesh::templates
