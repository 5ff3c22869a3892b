// cefm::Error: the one exception type the library throws.
//
// Every failure a caller can meet comes as a cefm::Error whose message names the file (or the
// array, or the parameter) and the problem, and whose kind says what sort of failure it is.
// The `cefm` command line maps each kind to its exit code (`exit_code`); the library itself
// never prints and never exits.
#pragma once

#include <stdexcept>
#include <string>

namespace cefm {

class Error : public std::runtime_error {
 public:
  enum class Kind {
    kInvalidInput,  // a mesh, labelling or array that is malformed or unsupported
    kIo,            // a file that cannot be opened, read or written
    kUsage,         // an unknown or out-of-range parameter, option or output format
    kInternal,      // a failure inside cefm (please report it with the input)
    kCancelled,     // the caller's cancel flag was raised (SegmentOptions::cancel)
  };

  Error(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  Kind kind() const noexcept { return kind_; }

 private:
  Kind kind_;
};

// The kind's name: "invalid input", "I/O", "usage", "internal" or "cancelled".
inline const char* to_string(Error::Kind kind) {
  switch (kind) {
    case Error::Kind::kInvalidInput:
      return "invalid input";
    case Error::Kind::kIo:
      return "I/O";
    case Error::Kind::kUsage:
      return "usage";
    case Error::Kind::kInternal:
      return "internal";
    case Error::Kind::kCancelled:
      return "cancelled";
  }
  return "internal";
}

// The exit code the `cefm` command line gives a failure of this kind: 2 usage, 3 invalid
// input, 4 I/O, 5 internal (a cancelled run counts as internal: the CLI never cancels).
inline int exit_code(Error::Kind kind) {
  switch (kind) {
    case Error::Kind::kUsage:
      return 2;
    case Error::Kind::kInvalidInput:
      return 3;
    case Error::Kind::kIo:
      return 4;
    case Error::Kind::kInternal:
    case Error::Kind::kCancelled:
      return 5;
  }
  return 5;
}

}  // namespace cefm
