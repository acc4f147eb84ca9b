// A test suite that shares one 4-shell sphere phantom image of VoxelMm mm voxels
// (labels 1..4, radii 78 80 86 92 mm), written once before the suite's first test.
#pragma once

#include <gtest/gtest.h>

#include <string>

#include "util/process.h"

namespace voxmesh::testutil {

template <int VoxelMm>
class SpherePhantomSuite : public testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    phantom_ = dir_->file("phantom" + std::to_string(VoxelMm) + ".nii.gz");
    auto r =
        run_voxmesh({"phantom", "sphere4", "-o", phantom_, "--voxel", std::to_string(VoxelMm)});
    ASSERT_EQ(r.exit_code, 0) << r.err;
  }
  static void TearDownTestSuite() {
    delete dir_;
    dir_ = nullptr;
  }
  inline static TempDir* dir_ = nullptr;
  inline static std::string phantom_;
};

}  // namespace voxmesh::testutil
