// The rule of tests/test_data.h: a missing requirement skips a test outside CI and fails it
// when CI is set, in a test body as in a fixture's SetUp.
#include <gtest/gtest-spi.h>
#include <gtest/gtest.h>

#include <cstdlib>
#include <string>

#include "test_data.h"

namespace cefm {
namespace {

// What CEFM_REQUIRE_PATH reported for a missing path, and whether the code after it ran.
struct Outcome {
  int skips = 0, failures = 0;
  bool went_on = false;
  std::string message;
};

void require_missing(bool* went_on) {
  CEFM_REQUIRE_PATH("/no/such/cefm/data", "test data (CEFM_DATA_DIR)");
  *went_on = true;
}

// require_missing with CI set to `ci` (unset when null), the environment restored after.
Outcome run_with_ci(const char* ci) {
  const char* before = std::getenv("CI");
  const std::string saved = before != nullptr ? before : "";
  if (ci != nullptr) {
    setenv("CI", ci, 1);
  } else {
    unsetenv("CI");
  }
  Outcome o;
  ::testing::TestPartResultArray results;
  {
    ::testing::ScopedFakeTestPartResultReporter reporter(
        ::testing::ScopedFakeTestPartResultReporter::INTERCEPT_ONLY_CURRENT_THREAD, &results);
    require_missing(&o.went_on);
  }
  if (before != nullptr) {
    setenv("CI", saved.c_str(), 1);
  } else {
    unsetenv("CI");
  }
  for (int i = 0; i < results.size(); ++i) {
    const ::testing::TestPartResult& r = results.GetTestPartResult(i);
    o.skips += r.skipped();
    o.failures += r.failed();
    o.message += r.message();
  }
  return o;
}

TEST(TestDataRule, MissingDataSkipsOutsideCi) {
  for (const char* ci : {static_cast<const char*>(nullptr), "", "0", "false"}) {
    SCOPED_TRACE(ci == nullptr ? "CI unset" : std::string("CI=") + ci);
    const Outcome o = run_with_ci(ci);
    EXPECT_EQ(o.skips, 1);
    EXPECT_EQ(o.failures, 0);
    EXPECT_FALSE(o.went_on);
    EXPECT_NE(o.message.find("test data (CEFM_DATA_DIR) missing: /no/such/cefm/data"),
              std::string::npos)
        << o.message;
  }
}

TEST(TestDataRule, MissingDataFailsUnderCi) {
  for (const char* ci : {"true", "1"}) {
    SCOPED_TRACE(std::string("CI=") + ci);
    const Outcome o = run_with_ci(ci);
    EXPECT_EQ(o.skips, 0);
    EXPECT_EQ(o.failures, 1);
    EXPECT_FALSE(o.went_on);
    EXPECT_NE(o.message.find("missing: /no/such/cefm/data (required when CI is set)"),
              std::string::npos)
        << o.message;
  }
}

}  // namespace
}  // namespace cefm
