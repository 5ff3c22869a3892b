# Sourced by cefm's shell tests: the rule of tests/test_data.h for a missing requirement (the
# data folder, a Debian package, a tool). Outside CI the test skips, exit 77 (CTest's
# SKIP_RETURN_CODE); under CI (CI set to anything but "", "0" or "false") it fails, exit 1.

# True when this is a CI run.
cefm_in_ci() {
  case "${CI:-}" in
    "" | 0 | false) return 1 ;;
    *) return 0 ;;
  esac
}

# cefm_missing MESSAGE: ends the test for a missing requirement.
cefm_missing() {
  if cefm_in_ci; then
    echo "FAIL: $* (required when CI is set)"
    exit 1
  fi
  echo "SKIP: $*"
  exit 77
}
