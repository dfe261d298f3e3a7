#pragma once
// Kernel sources embedded into the library at build time
// (cmake/embed_kernels.cmake). Nothing is read from disk at run time.
#include <string>
#include <string_view>
#include <vector>

namespace sensorcl {

namespace detail {
struct EmbeddedFile {
  std::string_view name;
  std::string_view content;
};
const std::vector<EmbeddedFile>& embedded_kernel_files();
}  // namespace detail

// The source of `name` (e.g. "raycast.cl") with every `#include "x.h"` of an
// embedded header expanded in place, each header once. Throws sensorcl::Error
// for unknown names.
std::string kernel_source(std::string_view name);

// A user's kernel source, with its quoted includes of embedded headers
// (e.g. "raycast.h", "philox.h") expanded the same way.
std::string expand_kernel_text(std::string_view name, std::string_view text);

// Names of all embedded files, for diagnostics and tests.
std::vector<std::string> kernel_source_names();

}  // namespace sensorcl
