#pragma once
// The one exception type of the library. The CLI maps Kind::BadInput to exit code 2 and
// everything else to exit code 1.
#include <stdexcept>
#include <string>

namespace dsc {

class Error : public std::runtime_error {
 public:
  enum class Kind { BadInput, Internal };

  explicit Error(const std::string& message, Kind kind = Kind::BadInput)
      : std::runtime_error(message), kind_(kind) {}

  Kind kind() const noexcept { return kind_; }

 private:
  Kind kind_;
};

// Bad input naming the file: "<path>: <what>".
inline Error file_error(const std::string& path, const std::string& what) {
  return Error(path + ": " + what, Error::Kind::BadInput);
}

}  // namespace dsc
