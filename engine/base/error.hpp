#pragma once
// sensorcl::Error: the one exception type of the library. It says what went
// wrong and where (a file and line of an input, a device, a kernel name), so a
// user can act on it without a debugger.
#include <stdexcept>
#include <string>

namespace sensorcl {

class Error : public std::runtime_error {
public:
  Error(const std::string& what, const std::string& where)
      : std::runtime_error(where.empty() ? what : where + ": " + what), what_(what), where_(where) {}
  const std::string& reason() const noexcept { return what_; }
  const std::string& where() const noexcept { return where_; }

private:
  std::string what_;
  std::string where_;
};

}  // namespace sensorcl
