// Label selection: keep, drop, merge, their order and their validation errors.
#include <gtest/gtest.h>

#include "voxmesh/image/label_ops.h"

namespace voxmesh::image {
namespace {

// A 6 x 1 x 1 image with labels 0, 1, 2, 3, 4, 4.
LabelImage strip() {
  LabelImage im(ImageGeometry::axis_aligned({6, 1, 1}, Eigen::Vector3d::Ones()).value());
  im.labels() = {0, 1, 2, 3, 4, 4};
  return im;
}

std::vector<Label> apply(const LabelSelection& sel, Status* status = nullptr) {
  LabelImage im = strip();
  Status s = apply_label_selection(sel, im);
  if (status) *status = s;
  return im.labels();
}

TEST(LabelSelection, EmptySelectionChangesNothing) {
  Status s;
  EXPECT_EQ(apply({}, &s), (std::vector<Label>{0, 1, 2, 3, 4, 4}));
  EXPECT_TRUE(s.is_ok()) << s.message();
  EXPECT_TRUE(LabelSelection{}.validate().is_ok());
}

TEST(LabelSelection, KeepSendsEveryOtherLabelToBackground) {
  LabelSelection sel;
  sel.keep = {2, 4};
  Status s;
  EXPECT_EQ(apply(sel, &s), (std::vector<Label>{0, 0, 2, 0, 4, 4}));
  EXPECT_TRUE(s.is_ok()) << s.message();
}

TEST(LabelSelection, DropSendsTheseLabelsToBackground) {
  LabelSelection sel;
  sel.drop = {1, 4};
  EXPECT_EQ(apply(sel), (std::vector<Label>{0, 0, 2, 3, 0, 0}));
}

TEST(LabelSelection, DropOfAnAbsentLabelIsHarmless) {
  LabelSelection sel;
  sel.drop = {9, 65535};
  EXPECT_EQ(apply(sel), (std::vector<Label>{0, 1, 2, 3, 4, 4}));
}

TEST(LabelSelection, MergeRelabels) {
  LabelSelection sel;
  sel.merge = {{4, 3}};
  EXPECT_EQ(apply(sel), (std::vector<Label>{0, 1, 2, 3, 3, 3}));
  sel.merge = {{1, 65535}};  // the largest label is a valid target
  EXPECT_EQ(apply(sel), (std::vector<Label>{0, 65535, 2, 3, 4, 4}));
}

TEST(LabelSelection, MergesApplyInOrder) {
  LabelSelection chained;
  chained.merge = {{1, 2}, {2, 3}};  // 1 -> 2, then every 2 (the former 1s too) -> 3
  EXPECT_EQ(apply(chained), (std::vector<Label>{0, 3, 3, 3, 4, 4}));
  LabelSelection reversed;
  reversed.merge = {{2, 3}, {1, 2}};  // 2 -> 3 first, so the 1s stop at 2
  EXPECT_EQ(apply(reversed), (std::vector<Label>{0, 2, 3, 3, 4, 4}));
}

TEST(LabelSelection, SelfMergeAndChainsAreNoCycle) {
  LabelSelection sel;
  sel.merge = {{3, 3}, {1, 2}, {2, 4}};
  EXPECT_TRUE(sel.validate().is_ok());
  EXPECT_EQ(apply(sel), (std::vector<Label>{0, 4, 4, 3, 4, 4}));
}

TEST(LabelSelection, MergeIntoBackgroundDrops) {
  LabelSelection sel;
  sel.merge = {{3, 0}};
  Status s;
  EXPECT_EQ(apply(sel, &s), (std::vector<Label>{0, 1, 2, 0, 4, 4}));
  EXPECT_TRUE(s.is_ok()) << s.message();
}

TEST(LabelSelection, MergeComesBeforeKeepAndDrop) {
  LabelSelection keep_target;
  keep_target.merge = {{4, 3}};
  keep_target.keep = {3};  // the merged voxels now carry 3 and are kept
  EXPECT_EQ(apply(keep_target), (std::vector<Label>{0, 0, 0, 3, 3, 3}));

  LabelSelection keep_source;
  keep_source.merge = {{4, 3}};
  keep_source.keep = {4, 1};  // no voxel carries 4 any more
  EXPECT_EQ(apply(keep_source), (std::vector<Label>{0, 1, 0, 0, 0, 0}));

  LabelSelection drop_target;
  drop_target.merge = {{1, 2}};
  drop_target.drop = {2};
  EXPECT_EQ(apply(drop_target), (std::vector<Label>{0, 0, 0, 3, 4, 4}));
}

TEST(LabelSelection, NothingLeftIsEmptyLabels) {
  for (LabelSelection sel : {LabelSelection{{}, {9}, {}}, LabelSelection{{}, {}, {1, 2, 3, 4}},
                             LabelSelection{{{1, 0}, {2, 0}, {3, 0}, {4, 0}}, {}, {}}}) {
    Status s;
    apply(sel, &s);
    EXPECT_EQ(s.code(), ErrorCode::kEmptyLabels) << s.message();
    EXPECT_NE(s.message().find("no non-background voxel"), std::string::npos) << s.message();
  }
}

struct InvalidCase {
  std::string name;
  LabelSelection selection;
  std::string message;
};

class LabelSelectionInvalid : public testing::TestWithParam<InvalidCase> {};

TEST_P(LabelSelectionInvalid, RefusedBeforeTheImageIsTouched) {
  const InvalidCase& c = GetParam();
  const Status v = c.selection.validate();
  EXPECT_EQ(v.code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(v.message(), c.message);
  // The message names the problem in library terms, not a CLI flag.
  EXPECT_EQ(v.message().find("--"), std::string::npos) << v.message();

  LabelImage im = strip();
  const Status s = apply_label_selection(c.selection, im);
  EXPECT_EQ(s.code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(s.message(), c.message);
  EXPECT_EQ(im.labels(), strip().labels());
}

INSTANTIATE_TEST_SUITE_P(
    Cases, LabelSelectionInvalid,
    testing::Values(InvalidCase{"keep_background",
                                {{}, {1, 0}, {}},
                                "the label selection cannot keep background label 0"},
                    InvalidCase{
                        "keep_and_drop", {{}, {2, 3}, {3}}, "label 3 is both kept and dropped"},
                    InvalidCase{"merge_background",
                                {{{0, 2}}, {}, {}},
                                "cannot merge background label 0 into a tissue"},
                    InvalidCase{"merge_cycle",
                                {{{1, 2}, {2, 1}}, {}, {}},
                                "label merges form a cycle (1:2:1): which label would be left "
                                "depends only on their order"},
                    InvalidCase{"merge_chain_cycle",
                                {{{4, 3}, {1, 2}, {2, 3}, {3, 1}}, {}, {}},
                                "label merges form a cycle (1:2:3:1): which label would be left "
                                "depends only on their order"}),
    [](const testing::TestParamInfo<InvalidCase>& i) { return i.param.name; });

}  // namespace
}  // namespace voxmesh::image
