#include "sensorcl/engine/base/text_encoding.hpp"

#include <algorithm>
#include <cstddef>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

namespace {

constexpr size_t kSniffBytes = 64;

std::string_view by_byte_order_mark(std::string_view s) {
  using namespace std::string_view_literals;
  if (s.starts_with("\xFF\xFE\0\0"sv)) return "UTF-32LE";
  if (s.starts_with("\0\0\xFE\xFF"sv)) return "UTF-32BE";
  if (s.starts_with("\xFF\xFE"sv)) return "UTF-16LE";
  if (s.starts_with("\xFE\xFF"sv)) return "UTF-16BE";
  return {};
}

// Which byte positions (mod `period`) hold NULs: ASCII in UTF-16LE is
// "c\0", in UTF-16BE "\0c", in UTF-32LE "c\0\0\0".
bool nuls_only_at(std::string_view s, size_t period, size_t text_lane) {
  if (s.size() < period) return false;
  for (size_t i = 0; i + period <= s.size(); i += period)
    for (size_t k = 0; k < period; ++k)
      if ((s[i + k] == '\0') == (k == text_lane)) return false;
  return true;
}

}  // namespace

std::string detect_wide_encoding(std::string_view head) {
  head = head.substr(0, kSniffBytes);
  if (const auto bom = by_byte_order_mark(head); !bom.empty()) return std::string(bom);
  if (head.find('\0') == std::string_view::npos) return {};
  if (nuls_only_at(head, 4, 0)) return "UTF-32LE";
  if (nuls_only_at(head, 4, 3)) return "UTF-32BE";
  if (nuls_only_at(head, 2, 0)) return "UTF-16LE";
  if (nuls_only_at(head, 2, 1)) return "UTF-16BE";
  return "binary";
}

void check_text_encoding(std::string_view head, const std::string& where) {
  const std::string encoding = detect_wide_encoding(head);
  if (encoding.empty()) return;
  if (encoding == "binary")
    throw Error("the file holds NUL bytes where text is expected: binary data, not a text file", where);
  throw Error("the file is " + encoding + " text; save it as ASCII or UTF-8", where);
}

}  // namespace sensorcl
