// OFF files (Geomview Object File Format), ASCII.
//
// Accepted: an "OFF", "COFF", "NOFF", "CNOFF", "STOFF" ... header line holding only the
// keyword, a counts line (vertices faces edges), vertex lines (with normals under N, a 1-, 3-
// or 4-value colour under C, then two texture coordinates under ST, which become
// Mesh::texcoords) and face lines ("n i0 .. in-1", then a colour under COFF). Not accepted:
// comments, counts on the header line, 4-D or n-D vertices and binary OFF (OpenMesh's
// reader misreads them).
#include "sensorcl/engine/base/text_encoding.hpp"
#include "sensorcl/scene/mesh_io_detail.hpp"

namespace sensorcl::mesh_io {
namespace {

// ---------------------------------------------------------------------------------------
// OFF scan. OpenMesh's OFF reader takes the first line as the header, reads counts and
// numbers with `>>` (no comments; a failed read leaves the stream failed and the rest of the
// faces become copies of the last one) and reads face colours only under a COFF header.
// ---------------------------------------------------------------------------------------

struct OffLayout {
  bool texcoords = false, normals = false, colors = false;
};

OffLayout parse_off_magic(string_view line, const fs::path& file) {
  const auto t = split(line);
  string_view m = t.empty() ? string_view() : t[0];
  OffLayout layout;
  if (m.substr(0, 2) == "ST") {  // texture coordinates
    layout.texcoords = true;
    m.remove_prefix(2);
  }
  if (m.substr(0, 1) == "C") {
    layout.colors = true;
    m.remove_prefix(1);
  }
  if (m.substr(0, 1) == "N") {
    layout.normals = true;
    m.remove_prefix(1);
  }
  if (m.substr(0, 1) == "4" || m.substr(0, 1) == "n")
    fail("OFF with 4-D or n-D vertices is not supported", file);
  if (m != "OFF") fail("not an OFF file (first line is not an OFF header)", file);
  if (t.size() > 1 && t[1] == "BINARY")
    fail(
        "binary OFF is not supported (OpenMesh's binary OFF reader does not follow the "
        "Geomview layout)",
        file);
  if (t.size() > 1)
    fail(
        "OFF header line must hold only the keyword; OpenMesh's reader ignores anything "
        "after it, such as counts",
        file);
  return layout;
}

std::vector<string_view> next_off_line(LineReader& lines, const std::string& what,
                                       const fs::path& file) {
  string_view line;
  if (!lines.next_nonblank(line)) fail("OFF file is truncated: " + what + " is missing", file);
  auto t = split(line);
  if (t[0][0] == '#')
    fail(at_line(lines.number()) + "comments are not supported by OpenMesh's OFF reader", file);
  return t;
}

// OpenMesh reads a COFF colour as the 1, 3 or 4 values after the numbers it needs (and
// before any texture coordinates), ignores 2 and complains on stderr about more.
void check_off_colour(size_t values, const OffLayout& layout, const std::string& name, size_t line,
                      const fs::path& file) {
  if (layout.colors && (values == 2 || values > 4))
    fail(at_line(line) + name + " has " + std::to_string(values) +
             " colour values; a COFF colour has 1, 3 or 4",
         file);
}

// Colour and texture values must be numbers: OpenMesh's `>>` reads "25F" as 25 and "x" as
// 0 without a word (and the stream's failure then spoils every later value).
void check_off_values(const std::vector<string_view>& t, size_t first, const std::string& name, size_t line,
                      const fs::path& file) {
  float v = 0.0f;
  for (size_t k = first; k < t.size(); ++k)
    if (parse_real(t[k], v) != Number::ok)
      fail(at_line(line) + name + " has a malformed colour or texture value " + quote(t[k]), file);
}

// After a vertex's position (and normal): its colour under COFF, then exactly two texture
// coordinates under STOFF.
void check_off_vertex_extras(const std::vector<string_view>& t, size_t needed, const OffLayout& layout,
                             const std::string& name, size_t line, const fs::path& file) {
  if (!layout.colors && !layout.texcoords) return;  // extra values are ignored by the reader
  check_off_values(t, needed, name, line, file);
  size_t colour_values = t.size() - needed;
  if (layout.texcoords) {
    if (colour_values < 2)
      fail(at_line(line) + name + " has " + std::to_string(colour_values) +
               " texture coordinate(s); an ST OFF vertex has 2",
           file);
    colour_values -= 2;
  }
  check_off_colour(colour_values, layout, name, line, file);
}

void check_off_vertex(LineReader& lines, const OffLayout& layout, size_t i, const fs::path& file) {
  const std::string name = "vertex " + std::to_string(i);
  const auto t = next_off_line(lines, name, file);
  const size_t needed = layout.normals ? 6 : 3;
  if (t.size() < needed)
    fail(at_line(lines.number()) + name + " needs " + std::to_string(needed) + " numbers", file);
  float v = 0.0f;
  for (size_t k = 0; k < needed; ++k) {
    const Number n = parse_real(t[k], v);
    if (n == Number::non_finite && k < 3) fail(name + " is not finite (NaN or Inf)", file);
    if (n != Number::ok) fail(at_line(lines.number()) + "malformed number " + quote(t[k]), file);
  }
  check_off_vertex_extras(t, needed, layout, name, lines.number(), file);
}

void check_off_face(LineReader& lines, const OffLayout& layout, size_t i, Expected& ex,
                    const fs::path& file) {
  const std::string name = "face " + std::to_string(i);
  const auto t = next_off_line(lines, name, file);
  long long corners = 0;
  if (!parse_int(t[0], corners)) fail(at_line(lines.number()) + "malformed " + name, file);
  count_face(corners, i, ex, file);
  if (t.size() < 1 + static_cast<size_t>(corners))
    fail(at_line(lines.number()) + name + " lists fewer than its " + std::to_string(corners) +
             " vertex indices",
         file);
  long long index = 0;
  for (size_t k = 1; k <= static_cast<size_t>(corners); ++k) {
    if (!parse_int(t[k], index))
      fail(at_line(lines.number()) + "malformed index " + quote(t[k]), file);
    if (index < 0 || static_cast<unsigned long long>(index) >= ex.vertices)
      fail(at_line(lines.number()) + name + " refers to vertex " + std::to_string(index) + " but the file has " +
               std::to_string(ex.vertices) + " vertices (numbered from 0)",
           file);
  }
  const size_t rest = t.size() - 1 - static_cast<size_t>(corners);
  if (rest > 0 && !layout.colors)
    fail(at_line(lines.number()) + name +
             " has values after its indices (face colours?); "
             "OpenMesh's reader reads those only under a COFF header and would misread the file",
         file);
  check_off_values(t, t.size() - rest, name, lines.number(), file);
  check_off_colour(rest, layout, name, lines.number(), file);
}
}  // namespace

Expected scan_off(string_view data, const fs::path& file) {
  check_text_encoding(data, file.string());
  LineReader lines(data);
  string_view line;
  lines.next(line);
  const OffLayout layout = parse_off_magic(line, file);
  const auto t = next_off_line(lines, "the counts line", file);
  long long nv = -1, nf = -1, ne = -1;
  if (t.size() != 3 || !parse_int(t[0], nv) || !parse_int(t[1], nf) || !parse_int(t[2], ne) ||
      nv < 0 || nf < 0 || nv > std::numeric_limits<uint32_t>::max() ||
      nf > std::numeric_limits<uint32_t>::max())
    fail(at_line(lines.number()) +
             "OFF counts line must hold three integers: vertices, "
             "faces, edges",
         file);
  Expected ex;
  ex.vertices = static_cast<size_t>(nv);
  for (size_t i = 0; i < ex.vertices; ++i) check_off_vertex(lines, layout, i, file);
  for (size_t i = 0; i < static_cast<size_t>(nf); ++i) check_off_face(lines, layout, i, ex, file);
  return ex;
}

}  // namespace sensorcl::mesh_io
