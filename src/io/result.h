// What every cefm reader and writer returns: a value, or an error naming the file, the
// position in it (line, byte offset or JSON path) and the problem.
#pragma once

#include <string>
#include <utility>
#include <variant>

namespace cefm::io {

struct IoError {
  enum class Kind {
    kInvalid,  // the file is not a well-formed or supported input (exit code 3)
    kIo,       // the file cannot be opened, read or written (exit code 4)
  };
  Kind kind = Kind::kInvalid;
  std::string file;
  std::string where;   // "line 12", "byte 3400", "accessor 3"; empty when not applicable
  std::string reason;  // what is wrong, in words a user understands
  // "file: where: reason" (or "file: reason").
  std::string message() const {
    std::string m = file;
    if (!where.empty()) m += ": " + where;
    return m + ": " + reason;
  }
};

inline IoError invalid_input(std::string file, std::string where, std::string reason) {
  return IoError{IoError::Kind::kInvalid, std::move(file), std::move(where), std::move(reason)};
}
inline IoError io_failure(std::string file, std::string reason) {
  return IoError{IoError::Kind::kIo, std::move(file), {}, std::move(reason)};
}

template <typename T>
class Result {
 public:
  Result(T value) : v_(std::move(value)) {}        // NOLINT: implicit by design
  Result(IoError error) : v_(std::move(error)) {}  // NOLINT
  bool ok() const { return v_.index() == 0; }
  explicit operator bool() const { return ok(); }
  T& value() & { return std::get<0>(v_); }
  const T& value() const& { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }
  const IoError& error() const { return std::get<1>(v_); }

 private:
  std::variant<T, IoError> v_;
};

struct Ok {};
using Status = Result<Ok>;

}  // namespace cefm::io
