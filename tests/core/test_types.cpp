// Index and label types: the checked narrowing helper and the type limits.
#include <gtest/gtest.h>

#include <cstdint>
#include <limits>
#include <type_traits>

#include "voxmesh/core/types.h"

namespace voxmesh {
namespace {

TEST(Types, Limits) {
  static_assert(std::is_same_v<Index, std::int32_t>);
  static_assert(std::is_same_v<Label, std::uint16_t>);
  EXPECT_EQ(kMaxIndex, 2147483647);
  EXPECT_EQ(kMaxLabel, 65535);
  EXPECT_EQ(kBackground, 0);
}

TEST(CheckedIndex, AcceptsTheWholeIndexRange) {
  for (std::int64_t n : {std::int64_t{0}, std::int64_t{1}, std::int64_t{123456789}, kMaxIndex}) {
    const auto r = checked_index(n, "nodes");
    ASSERT_TRUE(r) << n << ": " << r.status().message();
    EXPECT_EQ(static_cast<std::int64_t>(*r), n);
  }
}

TEST(CheckedIndex, RefusesWhatDoesNotFitAndNamesTheLimit) {
  for (std::int64_t n :
       {kMaxIndex + 1, std::int64_t{1} << 40, std::int64_t{-1},
        std::numeric_limits<std::int64_t>::min(), std::numeric_limits<std::int64_t>::max()}) {
    const auto r = checked_index(n, "mesh nodes");
    ASSERT_FALSE(r) << n;
    EXPECT_EQ(r.status().code(), ErrorCode::kTooLarge);
    const std::string& m = r.status().message();
    EXPECT_EQ(m.find("mesh nodes"), 0u) << m;                      // what was counted
    EXPECT_NE(m.find(std::to_string(n)), std::string::npos) << m;  // how many
    EXPECT_NE(m.find("2147483647"), std::string::npos) << m;       // the limit
  }
}

}  // namespace
}  // namespace voxmesh
