#include <gtest/gtest.h>

#include <cmath>

#include "voxmesh/fem/sphere_model.h"

namespace voxmesh::fem {
namespace {

TEST(ShellModel, StandardModelsAreValid) {
  EXPECT_TRUE(standard_four_shell().validate());
  EXPECT_TRUE(standard_three_shell().validate());
  EXPECT_TRUE(standard_four_shell().isotropic());
  EXPECT_EQ(standard_four_shell().num_shells(), 4);
}

TEST(ShellModel, ShellOfRadius) {
  const ShellModel m = standard_four_shell();
  EXPECT_EQ(m.shell_of(0), 0);
  EXPECT_EQ(m.shell_of(77.9), 0);
  EXPECT_EQ(m.shell_of(78), 1);
  EXPECT_EQ(m.shell_of(91.99), 3);
  EXPECT_EQ(m.shell_of(92), 4);
}

TEST(ShellModel, InvalidModelsAreRefused) {
  ShellModel m = standard_four_shell();
  m.radii_mm[2] = 79;
  EXPECT_EQ(m.validate().code(), ErrorCode::kInvalidArgument);
  m = standard_four_shell();
  m.sigma_tangential.pop_back();
  EXPECT_EQ(m.validate().code(), ErrorCode::kInvalidArgument);
  m = standard_four_shell();
  m.sigma_radial[0] = 0;
  EXPECT_EQ(m.validate().code(), ErrorCode::kInvalidArgument);
  EXPECT_EQ(ShellModel{}.validate().code(), ErrorCode::kInvalidArgument);
}

TEST(ShellModel, AnisotropyKeepsTheVolumeConstraint) {
  const ShellModel m = with_anisotropic_shell(standard_four_shell(), 2, 10);
  EXPECT_FALSE(m.isotropic());
  EXPECT_NEAR(m.sigma_tangential[2] / m.sigma_radial[2], 10, 1e-12);
  EXPECT_NEAR(m.sigma_radial[2] * m.sigma_tangential[2] * m.sigma_tangential[2], 1e-6, 1e-18);
}

}  // namespace
}  // namespace voxmesh::fem
