// Status and Result: error codes, checked value access, propagation.
#include <gtest/gtest.h>

#include <memory>
#include <set>
#include <string>
#include <type_traits>
#include <vector>

#include "voxmesh/core/status.h"

namespace voxmesh {
namespace {

constexpr ErrorCode kAllCodes[] = {
    ErrorCode::kOk,           ErrorCode::kInvalidArgument,
    ErrorCode::kFileNotFound, ErrorCode::kUnsupportedFormat,
    ErrorCode::kCorruptFile,  ErrorCode::kInvalidGeometry,
    ErrorCode::kTooLarge,     ErrorCode::kEmptyLabels,
    ErrorCode::kIoError,      ErrorCode::kQualityFailure,
    ErrorCode::kInternal,
};

TEST(ErrorCodeName, EveryCodeHasItsOwnName) {
  std::set<std::string> names;
  for (ErrorCode c : kAllCodes) {
    const std::string name = error_code_name(c);
    EXPECT_FALSE(name.empty());
    EXPECT_NE(name, "unknown") << static_cast<int>(c);
    names.insert(name);
  }
  EXPECT_EQ(names.size(), std::size(kAllCodes));
  EXPECT_STREQ(error_code_name(ErrorCode::kOk), "ok");
  EXPECT_STREQ(error_code_name(ErrorCode::kInternal), "internal error");
  EXPECT_STREQ(error_code_name(ErrorCode::kEmptyLabels), "no labels to mesh");
}

TEST(ErrorCodeName, ValueOutsideTheEnumIsUnknown) {
  EXPECT_STREQ(error_code_name(static_cast<ErrorCode>(1000)), "unknown");
}

TEST(Status, DefaultAndOkAreOk) {
  const Status d;
  EXPECT_TRUE(d.is_ok());
  EXPECT_TRUE(static_cast<bool>(d));
  EXPECT_EQ(d.code(), ErrorCode::kOk);
  EXPECT_TRUE(d.message().empty());
  EXPECT_TRUE(Status::ok().is_ok());
}

TEST(Status, ErrorKeepsCodeAndMessage) {
  for (ErrorCode c : kAllCodes) {
    if (c == ErrorCode::kOk) continue;
    const Status s = Status::error(c, "what went wrong");
    EXPECT_FALSE(s.is_ok());
    EXPECT_FALSE(static_cast<bool>(s));
    EXPECT_EQ(s.code(), c);
    EXPECT_EQ(s.message(), "what went wrong");
  }
}

struct Point {
  int x = 0;
  int y = 0;
};

TEST(Result, HoldsAValue) {
  Result<int> r = 42;
  ASSERT_TRUE(r);
  EXPECT_TRUE(r.is_ok());
  EXPECT_TRUE(r.status().is_ok());
  EXPECT_EQ(*r, 42);
  EXPECT_EQ(r.value(), 42);
  *r = 7;
  EXPECT_EQ(r.value(), 7);

  Result<Point> p = Point{3, 4};
  EXPECT_EQ(p->x, 3);
  p->y = 5;
  const Result<Point>& cp = p;
  EXPECT_EQ(cp->y, 5);
  EXPECT_EQ((*cp).x, 3);
  EXPECT_EQ(cp.value().y, 5);
}

TEST(Result, HoldsAnError) {
  Result<int> r = Status::error(ErrorCode::kCorruptFile, "truncated header");
  EXPECT_FALSE(r);
  EXPECT_FALSE(r.is_ok());
  EXPECT_EQ(r.status().code(), ErrorCode::kCorruptFile);
  EXPECT_EQ(r.status().message(), "truncated header");
}

TEST(Result, MoveOnlyValuesMoveOut) {
  Result<std::unique_ptr<int>> r = std::make_unique<int>(5);
  ASSERT_TRUE(r);
  std::unique_ptr<int> a = std::move(*r);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(*a, 5);

  Result<std::unique_ptr<int>> s = std::make_unique<int>(6);
  std::unique_ptr<int> b = std::move(s).value();
  EXPECT_EQ(*b, 6);

  Result<std::unique_ptr<int>> t = std::make_unique<int>(8);
  std::unique_ptr<int> c = *std::move(t);
  EXPECT_EQ(*c, 8);
}

TEST(Result, FromOkStatusIsAnInternalError) {
  // An OK Status carries no value: the Result must not be left with neither.
  Result<int> r = Status::ok();
  EXPECT_FALSE(r);
  EXPECT_EQ(r.status().code(), ErrorCode::kInternal);
  EXPECT_NE(r.status().message().find("OK Status"), std::string::npos) << r.status().message();

  Result<std::vector<int>> v(Status{});
  EXPECT_FALSE(v);
  EXPECT_EQ(v.status().code(), ErrorCode::kInternal);
}

TEST(Result, ValueOr) {
  const Result<int> ok = 3;
  const Result<int> bad = Status::error(ErrorCode::kTooLarge, "x");
  EXPECT_EQ(ok.value_or(-1), 3);
  EXPECT_EQ(bad.value_or(-1), -1);

  Result<std::string> s = std::string("value");
  EXPECT_EQ(s.value_or("fallback"), "value");
  Result<std::string> e = Status::error(ErrorCode::kIoError, "x");
  EXPECT_EQ(e.value_or("fallback"), "fallback");

  Result<std::unique_ptr<int>> m = std::make_unique<int>(9);
  std::unique_ptr<int> got = std::move(m).value_or(nullptr);
  ASSERT_NE(got, nullptr);
  EXPECT_EQ(*got, 9);
  Result<std::unique_ptr<int>> n = Status::error(ErrorCode::kIoError, "x");
  EXPECT_EQ(std::move(n).value_or(nullptr), nullptr);
}

TEST(Result, ConvertsImplicitlyFromValueAndStatus) {
  static_assert(std::is_convertible_v<int, Result<int>>);
  static_assert(std::is_convertible_v<Status, Result<int>>);
  static_assert(std::is_convertible_v<Status, Result<std::string>>);
  static_assert(!std::is_convertible_v<Result<int>, int>);
  auto f = [](bool fail) -> Result<std::string> {
    if (fail) return Status::error(ErrorCode::kInvalidArgument, "no");
    return std::string("yes");
  };
  EXPECT_EQ(*f(false), "yes");
  EXPECT_EQ(f(true).status().message(), "no");
}

// Checked access: reading the value of an error Result aborts with one line naming
// the error, never undefined behaviour.
class ResultDeathTest : public testing::Test {
 protected:
  void SetUp() override { GTEST_FLAG_SET(death_test_style, "threadsafe"); }
};

constexpr const char* kAccessMessage =
    "voxmesh: internal error: Result accessed without a value: disk on fire";

TEST_F(ResultDeathTest, ValueOnErrorAborts) {
  Result<int> r = Status::error(ErrorCode::kIoError, "disk on fire");
  EXPECT_DEATH((void)r.value(), kAccessMessage);
  const Result<int>& c = r;
  EXPECT_DEATH((void)c.value(), kAccessMessage);
  EXPECT_DEATH((void)std::move(r).value(), kAccessMessage);
}

TEST_F(ResultDeathTest, DereferenceOnErrorAborts) {
  Result<int> r = Status::error(ErrorCode::kIoError, "disk on fire");
  EXPECT_DEATH((void)*r, kAccessMessage);
  const Result<int>& c = r;
  EXPECT_DEATH((void)*c, kAccessMessage);
  EXPECT_DEATH((void)*std::move(r), kAccessMessage);
}

TEST_F(ResultDeathTest, ArrowOnErrorAborts) {
  Result<Point> r = Status::error(ErrorCode::kIoError, "disk on fire");
  EXPECT_DEATH((void)r->x, kAccessMessage);
  const Result<Point>& c = r;
  EXPECT_DEATH((void)c->y, kAccessMessage);
}

TEST_F(ResultDeathTest, MoveOnlyValueOnErrorAborts) {
  Result<std::unique_ptr<int>> r = Status::error(ErrorCode::kIoError, "disk on fire");
  EXPECT_DEATH(
      {
        std::unique_ptr<int> p = std::move(*r);
        (void)p;
      },
      kAccessMessage);
}

TEST_F(ResultDeathTest, ResultFromOkStatusAbortsOnAccess) {
  Result<int> r = Status::ok();
  EXPECT_DEATH((void)*r, "Result accessed without a value: Result constructed from an OK Status");
}

TEST_F(ResultDeathTest, AbortMessageIsOneLine) {
  // The whole stderr of the dying child is the one line.
  Result<int> r = Status::error(ErrorCode::kInternal, "bad");
  EXPECT_DEATH((void)*r, "^voxmesh: internal error: Result accessed without a value: bad\n$");
}

// VOXMESH_RETURN_IF_ERROR propagates the first failing Status and goes on otherwise.
Status step(bool fail, std::vector<int>& trace, int id) {
  trace.push_back(id);
  return fail ? Status::error(ErrorCode::kCorruptFile, "step " + std::to_string(id) + " failed")
              : Status::ok();
}

Status run_steps(int fail_at, std::vector<int>& trace) {
  for (int i = 0; i < 3; ++i) VOXMESH_RETURN_IF_ERROR(step(i == fail_at, trace, i));
  return Status::ok();
}

Result<int> sum_steps(int fail_at, std::vector<int>& trace) {
  VOXMESH_RETURN_IF_ERROR(run_steps(fail_at, trace));
  return static_cast<int>(trace.size());
}

TEST(ReturnIfError, StopsAtTheFirstError) {
  std::vector<int> trace;
  const Status s = run_steps(1, trace);
  EXPECT_EQ(s.code(), ErrorCode::kCorruptFile);
  EXPECT_EQ(s.message(), "step 1 failed");
  EXPECT_EQ(trace, (std::vector<int>{0, 1}));

  trace.clear();
  EXPECT_TRUE(run_steps(-1, trace).is_ok());
  EXPECT_EQ(trace, (std::vector<int>{0, 1, 2}));
}

TEST(ReturnIfError, ConvertsAStatusIntoAResult) {
  std::vector<int> trace;
  const Result<int> bad = sum_steps(0, trace);
  EXPECT_FALSE(bad);
  EXPECT_EQ(bad.status().message(), "step 0 failed");
  trace.clear();
  const Result<int> good = sum_steps(-1, trace);
  ASSERT_TRUE(good);
  EXPECT_EQ(*good, 3);
}

}  // namespace
}  // namespace voxmesh
