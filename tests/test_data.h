// What a test needs from outside the build: the data folder (CEFM_DATA_DIR, by default
// ../shared/data), files of Debian packages (assimp-testmodels) and tools (Node.js with the
// glTF validator). One rule for every suite: when a requirement is missing, the test skips
// with a message that names it; under CI (the environment sets CI=true) it fails instead, so
// that a CI run without its data cannot pass without the quality gate, the evaluator
// reference or the CGAL comparison. tests/require.sh is the same rule for shell tests.
#pragma once

#include <gtest/gtest.h>

#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <string>

namespace cefm::test {

// True when this is a CI run: CI is set to anything but "", "0" or "false".
inline bool in_ci() {
  const char* ci = std::getenv("CI");
  return ci != nullptr && *ci != '\0' && std::strcmp(ci, "0") != 0 && std::strcmp(ci, "false") != 0;
}

// The data folder's subfolder or file `relative` (e.g. "psb/off").
inline std::filesystem::path data_path(const std::string& relative) {
  return std::filesystem::path(CEFM_DATA_DIR) / relative;
}

}  // namespace cefm::test

// Unless `condition` holds: skips the test with `message` (anything `<<` takes), or fails it
// under CI. Like GTEST_SKIP and FAIL it returns from the enclosing function, so use it in a
// test body or a fixture's SetUp (where it stops the test before its body runs).
#define CEFM_REQUIRE(condition, message)                   \
  do {                                                     \
    if (!(condition)) {                                    \
      if (::cefm::test::in_ci()) {                         \
        FAIL() << message << " (required when CI is set)"; \
      } else {                                             \
        GTEST_SKIP() << message;                           \
      }                                                    \
    }                                                      \
  } while (false)

// CEFM_REQUIRE for a file or folder that must exist; `what` says what it is and where it
// comes from, e.g. "PSB data (CEFM_DATA_DIR)" or "assimp-testmodels (Debian package)".
#define CEFM_REQUIRE_PATH(path, what) \
  CEFM_REQUIRE(std::filesystem::exists(path), (what) << " missing: " << (path))

// CEFM_REQUIRE_PATH for a path inside the data folder, e.g. CEFM_REQUIRE_DATA("psb/off").
#define CEFM_REQUIRE_DATA(relative) \
  CEFM_REQUIRE_PATH(::cefm::test::data_path(relative), "test data (CEFM_DATA_DIR)")
