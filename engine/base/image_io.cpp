#include "sensorcl/engine/base/image_io.hpp"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstring>
#include <exception>
#include <fstream>
#include <iterator>
#include <memory>
#include <span>
#include <string>
#include <type_traits>
#include <utility>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <png.h>
// jpeglib.h needs FILE and size_t declared first.
#include <jpeglib.h>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {
namespace {

constexpr const char* kNameAttribute = "sensorclChannel";

// EXR channel names for a Channel of n components (see the header's table).
std::vector<std::string> exr_names(uint32_t n) {
  if (n == 1) return {"Y"};
  if (n == 3) return {"R", "G", "B"};
  if (n == 4) return {"R", "G", "B", "A"};
  std::vector<std::string> names;
  // append, not "C" + to_string(c): GCC 12 warns falsely (-Wrestrict) on the latter
  for (uint32_t c = 0; c < n; ++c) names.push_back(std::string("C").append(std::to_string(c)));
  return names;
}

// Component names of a file's channel list in component order, or empty.
std::vector<std::string> components_of(const Imf::ChannelList& list) {
  std::vector<std::string> present;
  for (auto it = list.begin(); it != list.end(); ++it) present.emplace_back(it.name());
  if (present.empty()) return {};
  if (present.size() == 1) return present;  // "Y", "Z", "R", ...: one component
  for (uint32_t n : {3u, 4u, static_cast<uint32_t>(present.size())}) {
    if (n != present.size()) continue;
    auto wanted = exr_names(n);
    auto sorted = wanted;
    std::sort(sorted.begin(), sorted.end());
    auto have = present;
    std::sort(have.begin(), have.end());
    if (sorted == have) return wanted;
  }
  return {};
}

std::string list_names(const Imf::ChannelList& list) {
  std::string s;
  for (auto it = list.begin(); it != list.end(); ++it) s += (s.empty() ? "" : ", ") + std::string(it.name());
  return s.empty() ? "none" : s;
}

}  // namespace

void write_exr(const std::filesystem::path& path, const Channel& channel) {
  const std::string where = path.string();
  if (channel.width == 0 || channel.height == 0 || channel.components == 0)
    throw Error("cannot write an empty image (" + std::to_string(channel.width) + " x " +
                    std::to_string(channel.height) + " x " + std::to_string(channel.components) + ") as OpenEXR",
                where);
  const bool is_uint = channel.type() == ElementType::UInt32;
  if (!is_uint && channel.type() != ElementType::Float32)
    throw Error(std::string("OpenEXR holds float32 or uint32 channels; channel '") + channel.name + "' is " +
                    element_type_name(channel.type()) + " (write 8- and 16-bit images as PNG)",
                where);
  const size_t expected = size_t(channel.width) * channel.height * channel.components;
  if (channel.size() != expected)
    throw Error("channel '" + channel.name + "' has " + std::to_string(channel.size()) + " values, " +
                    std::to_string(channel.width) + " x " + std::to_string(channel.height) + " x " +
                    std::to_string(channel.components) + " = " + std::to_string(expected) + " expected",
                where);
  if (channel.width > uint32_t(INT32_MAX) || channel.height > uint32_t(INT32_MAX))
    throw Error("image too large for OpenEXR", where);
  try {
    Imf::Header header(static_cast<int>(channel.width), static_cast<int>(channel.height));
    header.compression() = Imf::ZIP_COMPRESSION;
    header.insert(kNameAttribute, Imf::StringAttribute(channel.name));
    const auto names = exr_names(channel.components);
    const Imf::PixelType type = is_uint ? Imf::UINT : Imf::FLOAT;
    for (const auto& n : names) header.channels().insert(n, Imf::Channel(type));

    Imf::FrameBuffer buffer;
    const size_t x_stride = 4 * size_t(channel.components), y_stride = x_stride * channel.width;  // 4-byte values
    // OpenEXR only reads through the slices; the cast drops const for its API.
    char* base = static_cast<char*>(const_cast<void*>(channel.data()));
    for (uint32_t c = 0; c < channel.components; ++c)
      buffer.insert(names[c], Imf::Slice(type, base + c * 4, x_stride, y_stride));

    Imf::OutputFile file(where.c_str(), header);
    file.setFrameBuffer(buffer);
    file.writePixels(static_cast<int>(channel.height));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(std::string("cannot write OpenEXR file: ") + e.what(), where);
  }
}


namespace {

std::vector<uint8_t> read_bytes(const std::filesystem::path& path);

// OpenEXR reads a channel list up to its empty name whatever the attribute's
// size says, and so reads the rest of the header out of step: the list must be
// entries "name\0" + 16 bytes, its empty name being its last byte.
// Returns the number of channels.
size_t check_exr_channel_list(std::string_view list, const std::string& where) {
  size_t pos = 0, channels = 0;
  while (pos < list.size() && list[pos] != '\0') {
    const size_t end = list.find('\0', pos);
    if (end == std::string_view::npos || list.size() - end - 1 < 16) break;
    pos = end + 1 + 16;
    ++channels;
  }
  if (pos + 1 != list.size() || list[pos] != '\0')
    throw Error("OpenEXR channel list does not end where its attribute size says: truncated or corrupt", where);
  return channels;
}

// The most values (channels x pixels) of one row the reader takes. OpenEXR
// sizes its line buffers from the header when a file is opened, before any
// pixel is read: rows x the compression's lines per chunk (up to 256), so
// this also bounds that allocation (2^22 values x 4 bytes x 256 = 4 GB would
// be too much: see kMaxChunkBytes).
constexpr size_t kMaxRowValues = size_t(1) << 22;

// The most pixels a PNG or JPEG reader decodes (134 Mpx, 16384 x 8192): the
// decoded image is held twice for a moment (decoder buffer, then the
// result), and a compressed file bounds nothing useful - a JPEG with
// arithmetic coding or a deflate stream expands by orders of magnitude.
constexpr size_t kMaxImagePixels = size_t(1) << 27;
// libjpeg's own working memory (a progressive file's coefficients: up to
// 6 bytes per pixel); beyond it libjpeg fails with "backing store not supported".
constexpr long kMaxJpegWorkingBytes = 512L << 20;

std::string too_many_pixels(uint64_t width, uint64_t height) {
  return std::to_string(width) + " x " + std::to_string(height) + " px is more than the reader's limit of " +
         std::to_string(kMaxImagePixels) + " px";
}
constexpr uint64_t kMaxChunkBytes = uint64_t(1) << 28;  // 256 MB

// Scan lines per chunk of each OpenEXR compression (none, RLE, ZIPS, ZIP,
// PIZ, PXR24, B44, B44A, DWAA, DWAB); unknown ones count as the largest.
uint64_t exr_lines_per_chunk(int compression) {
  static constexpr uint64_t kLines[] = {1, 1, 1, 16, 32, 16, 32, 32, 32, 256};
  return compression >= 0 && compression < 10 ? kLines[compression] : 256;
}

// Refuses a data window whose rows OpenEXR could not buffer within the limits.
void check_exr_row_size(std::string_view data_window, size_t channels, int compression, const std::string& where) {
  if (data_window.size() != 16) return;  // no data window: OpenEXR refuses the file
  int32_t box[4];
  std::memcpy(box, data_window.data(), 16);
  const int64_t width = int64_t(box[2]) - box[0] + 1;
  const uint64_t row_values = uint64_t(std::max<int64_t>(width, 0)) * std::max<size_t>(channels, 1);
  if (row_values > kMaxRowValues || row_values * 4 * exr_lines_per_chunk(compression) > kMaxChunkBytes)
    throw Error("OpenEXR rows of " + std::to_string(width) + " px x " + std::to_string(channels) +
                    " channels exceed the reader's limits (" + std::to_string(kMaxRowValues) + " values per row, " +
                    std::to_string(kMaxChunkBytes >> 20) + " MB per compressed chunk)",
                where);
}

// OpenEXR reads the value of a fixed-size type (box2i, v2f, ...) by its type,
// whatever its declared size, and a preview by its own width and height: a
// size that disagrees would leave OpenEXR reading the rest of the header out
// of step with the sizes checked here. The value sizes of OpenEXR 3.1's types.
void check_exr_value_size(const std::string& name, const std::string& type, std::string_view value,
                          const std::string& where) {
  static constexpr std::pair<std::string_view, size_t> kFixed[] = {
      {"box2i", 16},      {"box2f", 16},     {"box2d", 32},          {"v2i", 8},     {"v2f", 8},
      {"v2d", 16},        {"v3i", 12},       {"v3f", 12},            {"v3d", 24},    {"m33f", 36},
      {"m33d", 72},       {"m44f", 64},      {"m44d", 128},          {"int", 4},     {"float", 4},
      {"double", 8},      {"rational", 8},   {"timecode", 8},        {"keycode", 28}, {"tiledesc", 9},
      {"chromaticities", 32}, {"compression", 1}, {"lineOrder", 1}, {"envmap", 1},  {"deepImageState", 1}};
  size_t expected = std::string_view::npos;
  for (const auto& [t, n] : kFixed)
    if (type == t) expected = n;
  if (type == "preview" && value.size() >= 8) {
    uint32_t w = 0, h = 0;
    std::memcpy(&w, value.data(), 4);
    std::memcpy(&h, value.data() + 4, 4);
    expected = 8 + 4 * uint64_t(w) * h;
  }
  if (expected != std::string_view::npos && value.size() != expected)
    throw Error("OpenEXR header attribute '" + name + "' of type '" + type + "' has " + std::to_string(value.size()) +
                    " bytes, not the " + std::to_string(expected) + " its type takes: corrupt",
                where);
}

// OpenEXR allocates each header attribute's declared size before reading it,
// so a corrupt size in a small file asks for gigabytes. The file starts with
// the "v/1\x01" magic and a 4-byte version; then come headers of attributes
// "name\0type\0" + int32 size + value, each header ended by an empty name.
// A multi-part file (version flag 0x1000) has several headers, their list
// ended by one more empty name, and OpenEXR reads them all: every size of
// every header is checked against the bytes that remain. Anything else is
// left to OpenEXR.
void check_exr_attribute_sizes(std::string_view bytes, const std::string& where) {
  if (bytes.substr(0, 4) != std::string_view("\x76\x2f\x31\x01", 4)) return;
  if (bytes.size() < 8) throw Error("OpenEXR header is truncated", where);
  uint32_t version = 0;
  std::memcpy(&version, bytes.data() + 4, 4);
  const bool multipart = (version & 0x1000u) != 0;
  size_t pos = 8;
  auto cstring = [&]() -> std::string {
    const size_t end = bytes.find('\0', pos);
    if (end == std::string::npos) throw Error("OpenEXR header is truncated", where);
    std::string s(bytes.substr(pos, end - pos));
    pos = end + 1;
    return s;
  };
  // One header's attributes, up to and including its empty name.
  auto check_header = [&]() {
    size_t channels = 0;
    int compression = -1;
    std::string_view data_window;
    while (pos < bytes.size()) {
      const std::string name = cstring();
      if (name.empty()) return check_exr_row_size(data_window, channels, compression, where);
      const std::string type = cstring();
      if (bytes.size() - pos < 4) throw Error("OpenEXR header is truncated", where);
      int32_t size = 0;
      std::memcpy(&size, bytes.data() + pos, 4);  // little-endian, as the host
      pos += 4;
      if (size < 0 || size_t(size) > bytes.size() - pos)
        throw Error("OpenEXR header attribute '" + name + "' declares " + std::to_string(size) + " bytes, but only " +
                        std::to_string(bytes.size() - pos) + " remain in the file: truncated or corrupt",
                    where);
      const std::string_view value = bytes.substr(pos, size_t(size));
      if (type == "chlist") channels = check_exr_channel_list(value, where);
      check_exr_value_size(name, type, value, where);
      if (name == "dataWindow" && type == "box2i") data_window = value;
      if (name == "compression" && type == "compression") compression = static_cast<uint8_t>(value[0]);
      pos += size_t(size);
    }
    throw Error("OpenEXR header is truncated", where);
  };
  check_header();
  if (!multipart) return;
  while (true) {  // the other parts' headers, until the empty one that ends the list
    if (pos >= bytes.size()) throw Error("OpenEXR multi-part header list is truncated", where);
    if (bytes[pos] == '\0') return;
    check_header();
  }
}

// Reads the pixels in strips of about 16 MB, the values growing strip by
// strip: a header declaring a huge data window over a short file fails at
// its first missing strip instead of allocating the whole window first.
// T is float (pixel type FLOAT: HALF and UINT converted) or uint32_t (UINT).
template <class T>
std::vector<T> read_exr_rows(Imf::InputFile& file, const std::vector<std::string>& names, uint32_t width,
                             uint32_t components, const std::string& where) {
  constexpr Imf::PixelType kType = std::is_same_v<T, float> ? Imf::FLOAT : Imf::UINT;
  constexpr size_t kStripValues = size_t(1) << 22;  // 16 MB
  const size_t row_values = size_t(width) * components;
  if (row_values > kMaxRowValues)
    throw Error("OpenEXR rows of " + std::to_string(width) + " px x " + std::to_string(components) +
                    " channels exceed the reader's limit of " + std::to_string(kMaxRowValues) + " values",
                where);
  const Imath::Box2i window = file.header().dataWindow();
  const int64_t strip_rows = int64_t(std::max<size_t>(1, kStripValues / row_values));
  const size_t x_stride = sizeof(T) * components, y_stride = x_stride * width;
  std::vector<T> values;
  for (int64_t y0 = window.min.y; y0 <= window.max.y; y0 += strip_rows) {
    const int64_t y1 = std::min<int64_t>(window.max.y, y0 + strip_rows - 1);
    const size_t first = values.size();
    values.resize(first + size_t(y1 - y0 + 1) * row_values, T(0));
    const Imath::Box2i strip(Imath::V2i(window.min.x, static_cast<int>(y0)),
                             Imath::V2i(window.max.x, static_cast<int>(y1)));
    Imf::FrameBuffer buffer;
    for (uint32_t c = 0; c < components; ++c)
      buffer.insert(names[c], Imf::Slice::Make(kType, values.data() + first + c, strip, x_stride, y_stride));
    file.setFrameBuffer(buffer);
    file.readPixels(static_cast<int>(y0), static_cast<int>(y1));
  }
  return values;
}

bool all_uint(const Imf::ChannelList& list) {
  for (auto it = list.begin(); it != list.end(); ++it)
    if (it.channel().type != Imf::UINT) return false;
  return true;
}

}  // namespace

Channel read_exr(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error("no such file", where);
  const std::vector<uint8_t> bytes = read_bytes(path);
  check_exr_attribute_sizes(std::string_view(reinterpret_cast<const char*>(bytes.data()), bytes.size()), where);
  try {
    Imf::InputFile file(where.c_str());
    const Imf::Header& header = file.header();
    const Imath::Box2i window = header.dataWindow();
    const int64_t width = int64_t(window.max.x) - window.min.x + 1, height = int64_t(window.max.y) - window.min.y + 1;
    if (width <= 0 || height <= 0) throw Error("OpenEXR file has an empty data window", where);
    const auto names = components_of(header.channels());
    if (names.empty())
      throw Error("OpenEXR channels (" + list_names(header.channels()) +
                      ") are not Y, RGB, RGBA or C0..Cn-1, nor a single channel",
                  where);

    std::string name;
    if (const auto* attr = header.findTypedAttribute<Imf::StringAttribute>(kNameAttribute)) name = attr->value();
    const auto w = static_cast<uint32_t>(width), h = static_cast<uint32_t>(height);
    const auto n = static_cast<uint32_t>(names.size());
    if (all_uint(header.channels()))
      return Channel(std::move(name), w, h, n, read_exr_rows<uint32_t>(file, names, w, n, where));
    return Channel(std::move(name), w, h, n, read_exr_rows<float>(file, names, w, n, where));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(std::string("cannot read OpenEXR file: ") + e.what(), where);
  }
}

void write_png(const std::filesystem::path& path, const std::vector<uint8_t>& pixels, uint32_t width,
               uint32_t height, uint32_t channels) {
  const std::string where = path.string();
  if (width == 0 || height == 0) throw Error("cannot write an empty PNG", where);
  if (channels < 1 || channels > 4)
    throw Error("PNG needs 1 to 4 channels per pixel, got " + std::to_string(channels), where);
  if (width > uint32_t(INT32_MAX) / channels || height > uint32_t(INT32_MAX))
    throw Error("image too large for PNG", where);
  const size_t expected = size_t(width) * height * channels;
  if (pixels.size() != expected)
    throw Error(std::to_string(pixels.size()) + " bytes given, " + std::to_string(width) + " x " +
                    std::to_string(height) + " x " + std::to_string(channels) + " = " + std::to_string(expected) +
                    " expected",
                where);
  static constexpr png_uint_32 kFormats[] = {PNG_FORMAT_GRAY, PNG_FORMAT_GA, PNG_FORMAT_RGB, PNG_FORMAT_RGBA};
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = width;
  image.height = height;
  image.format = kFormats[channels - 1];
  const auto stride = static_cast<png_int_32>(width * channels);
  const int ok = png_image_write_to_file(&image, where.c_str(), 0, pixels.data(), stride, nullptr);
  const std::string message = image.message;
  png_image_free(&image);
  if (!ok) throw Error("cannot write PNG: " + (message.empty() ? std::string("libpng error") : message), where);
}

namespace {

std::vector<uint8_t> read_bytes(const std::filesystem::path& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw Error("image file not found", path.string());
  if (!std::filesystem::is_regular_file(path, ec)) throw Error("not a regular file", path.string());
  std::ifstream in(path, std::ios::binary);
  if (!in) throw Error(std::string("cannot open image file: ") + std::strerror(errno), path.string());
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) throw Error("cannot read image file", path.string());
  return bytes;
}

Rgb8Image decode_png(const std::vector<uint8_t>& bytes, const std::string& where) {
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_memory(&image, bytes.data(), bytes.size())) {
    const std::string message = image.message;
    png_image_free(&image);
    throw Error("cannot read PNG: " + (message.empty() ? std::string("libpng error") : message), where);
  }
  // RGBA then drop alpha: 8-bit output keeps colour unpremultiplied, so no
  // compositing onto a background colour happens.
  image.format = PNG_FORMAT_RGBA;
  Rgb8Image out;
  out.width = image.width;
  out.height = image.height;
  const size_t n = size_t(image.width) * image.height;
  if (n == 0 || n > kMaxImagePixels) {
    png_image_free(&image);
    throw Error(n == 0 ? std::string("PNG is empty (0 px)") : "PNG of " + too_many_pixels(image.width, image.height), where);
  }
  // Deflate expands at most 1032:1 and a pixel takes at least 1 bit, so a
  // file cannot hold more pixels than this: refuse before allocating them.
  const size_t max_pixels = bytes.size() * 1032 * 8;
  if (n > max_pixels) {
    png_image_free(&image);
    throw Error("PNG header declares " + std::to_string(image.width) + " x " + std::to_string(image.height) +
                    " px, more than its " + std::to_string(bytes.size()) +
                    " bytes can hold (deflate expands at most 1032:1): truncated or corrupt",
                where);
  }
  std::vector<uint8_t> rgba(n * 4);
  if (!png_image_finish_read(&image, nullptr, rgba.data(), 0, nullptr)) {
    const std::string message = image.message;
    png_image_free(&image);
    throw Error("cannot decode PNG: " + (message.empty() ? std::string("libpng error") : message), where);
  }
  png_image_free(&image);
  out.rgb.resize(n * 3);
  for (size_t i = 0; i < n; ++i)
    for (size_t c = 0; c < 3; ++c) out.rgb[i * 3 + c] = rgba[i * 4 + c];
  return out;
}

struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void jpeg_fail(j_common_ptr info) {
  auto* err = reinterpret_cast<JpegError*>(info->err);
  (*info->err->format_message)(info, err->message);
  std::longjmp(err->jump, 1);
}

// libjpeg reports corrupt or missing data as a warning (level -1) and goes
// on with grey pixels; a truncated or corrupt file is an error here.
void jpeg_warning_fails(j_common_ptr info, int level) {
  if (level < 0) jpeg_fail(info);
}

// Plain C-style decoding between setjmp and longjmp: no object with a
// destructor lives in this frame.
bool decode_jpeg_c(const uint8_t* data, size_t size, uint8_t** pixels, uint32_t* width, uint32_t* height,
                   JpegError* err) {
  jpeg_decompress_struct info;
  info.err = jpeg_std_error(&err->mgr);
  err->mgr.error_exit = jpeg_fail;
  err->mgr.emit_message = jpeg_warning_fails;
  err->message[0] = 0;
  *pixels = nullptr;
  if (setjmp(err->jump)) {
    jpeg_destroy_decompress(&info);
    std::free(*pixels);
    *pixels = nullptr;
    return false;
  }
  jpeg_create_decompress(&info);
  jpeg_mem_src(&info, data, static_cast<unsigned long>(size));
  info.mem->max_memory_to_use = kMaxJpegWorkingBytes;
  jpeg_read_header(&info, TRUE);
  if (size_t(info.image_width) * info.image_height > kMaxImagePixels) {
    std::snprintf(err->message, sizeof err->message, "JPEG of %u x %u px is more than the reader's limit of %zu px",
                  unsigned(info.image_width), unsigned(info.image_height), kMaxImagePixels);
    jpeg_destroy_decompress(&info);
    return false;
  }
  info.out_color_space = JCS_RGB;
  jpeg_start_decompress(&info);
  if (info.output_components != 3 || info.output_width == 0 || info.output_height == 0) {
    std::snprintf(err->message, sizeof err->message, "unsupported JPEG colour layout (%d components)",
                  info.output_components);
    jpeg_destroy_decompress(&info);
    return false;
  }
  // The buffer grows with the rows decoded, so a header that declares more
  // rows than the data holds fails before its whole size is allocated.
  const size_t stride = size_t(info.output_width) * 3;
  size_t rows_allocated = 0;
  while (info.output_scanline < info.output_height) {
    if (info.output_scanline == rows_allocated) {
      rows_allocated = std::min<size_t>(info.output_height, std::max<size_t>(16, 2 * rows_allocated));
      auto* grown = static_cast<uint8_t*>(std::realloc(*pixels, stride * rows_allocated));
      if (!grown) {
        std::snprintf(err->message, sizeof err->message, "out of memory");
        jpeg_destroy_decompress(&info);
        std::free(*pixels);
        *pixels = nullptr;
        return false;
      }
      *pixels = grown;
    }
    JSAMPROW row = *pixels + size_t(info.output_scanline) * stride;
    jpeg_read_scanlines(&info, &row, 1);
  }
  *width = info.output_width;
  *height = info.output_height;
  jpeg_finish_decompress(&info);
  jpeg_destroy_decompress(&info);
  return true;
}

Rgb8Image decode_jpeg(const std::vector<uint8_t>& bytes, const std::string& where) {
  JpegError err;
  uint8_t* pixels = nullptr;
  Rgb8Image out;
  if (!decode_jpeg_c(bytes.data(), bytes.size(), &pixels, &out.width, &out.height, &err))
    throw Error(std::string("cannot read JPEG: ") + (err.message[0] ? err.message : "libjpeg error"), where);
  out.rgb.assign(pixels, pixels + size_t(out.width) * out.height * 3);
  std::free(pixels);
  return out;
}

}  // namespace

// --- Typed PNG ------------------------------------------------------------------

namespace {

static constexpr uint8_t kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

struct PngFailure {
  std::jmp_buf jump;
  char message[256];
};

void png_fail(png_structp png, png_const_charp message) {
  auto* failure = static_cast<PngFailure*>(png_get_error_ptr(png));
  std::snprintf(failure->message, sizeof failure->message, "%s", message);
  std::longjmp(failure->jump, 1);
}

void png_ignore_warning(png_structp, png_const_charp) {}

int png_color_type(uint32_t components) {
  static constexpr int kTypes[] = {PNG_COLOR_TYPE_GRAY, PNG_COLOR_TYPE_GRAY_ALPHA, PNG_COLOR_TYPE_RGB,
                                   PNG_COLOR_TYPE_RGB_ALPHA};
  return kTypes[components - 1];
}

// 16-bit samples, big-endian in the file (png_set_swap: the host's order in
// memory). Plain C-style between setjmp and longjmp: no object with a
// destructor lives in this frame.
bool write_png16_c(const char* path, const uint16_t* samples, uint32_t width, uint32_t height, uint32_t components,
                   PngFailure* failure) {
  failure->message[0] = 0;
  FILE* file = std::fopen(path, "wb");
  if (!file) {
    std::snprintf(failure->message, sizeof failure->message, "cannot open for writing: %s", std::strerror(errno));
    return false;
  }
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, failure, png_fail, png_ignore_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info || setjmp(failure->jump)) {
    png_destroy_write_struct(&png, &info);
    std::fclose(file);
    if (!failure->message[0]) std::snprintf(failure->message, sizeof failure->message, "libpng error");
    return false;
  }
  png_init_io(png, file);
  png_set_IHDR(png, info, width, height, 16, png_color_type(components), PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if (std::endian::native == std::endian::little) png_set_swap(png);
  const size_t row = size_t(width) * components;
  for (uint32_t y = 0; y < height; ++y)
    png_write_row(png, reinterpret_cast<png_const_bytep>(samples + y * row));
  png_write_end(png, info);
  png_destroy_write_struct(&png, &info);
  return std::fclose(file) == 0;
}

struct PngSource {
  const uint8_t* data;
  size_t size, pos;
};

void png_read_memory(png_structp png, png_bytep out, png_size_t n) {
  auto* src = static_cast<PngSource*>(png_get_io_ptr(png));
  if (n > src->size - src->pos) png_error(png, "truncated PNG");
  std::memcpy(out, src->data + src->pos, n);
  src->pos += n;
}

// What decode_png_c found: the samples (malloc'ed) and their layout.
struct PngPixels {
  uint8_t* samples;
  uint32_t width, height, components, bit_depth;  // bit depth 8 or 16
};

// Decodes as stored: gray, gray + alpha, RGB, RGBA at 8 or 16 bits; palettes
// become RGB(A), gray below 8 bits becomes 8-bit, tRNS becomes alpha.
bool decode_png_c(const uint8_t* data, size_t size, PngPixels* out, PngFailure* failure) {
  failure->message[0] = 0;
  out->samples = nullptr;
  PngSource src{data, size, 0};
  png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, failure, png_fail, png_ignore_warning);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!info || setjmp(failure->jump)) {
    png_destroy_read_struct(&png, &info, nullptr);
    std::free(out->samples);
    out->samples = nullptr;
    if (!failure->message[0]) std::snprintf(failure->message, sizeof failure->message, "libpng error");
    return false;
  }
  png_set_read_fn(png, &src, png_read_memory);
  png_read_info(png, info);
  png_set_palette_to_rgb(png);
  png_set_expand_gray_1_2_4_to_8(png);
  if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
  if (png_get_bit_depth(png, info) == 16 && std::endian::native == std::endian::little) png_set_swap(png);
  const int passes = png_set_interlace_handling(png);
  png_read_update_info(png, info);
  out->width = png_get_image_width(png, info);
  out->height = png_get_image_height(png, info);
  out->components = png_get_channels(png, info);
  out->bit_depth = png_get_bit_depth(png, info);
  const size_t row = png_get_rowbytes(png, info), pixels = size_t(out->width) * out->height;
  // Deflate expands at most 1032:1 and a pixel takes at least 1 bit: refuse
  // sizes the file cannot hold before allocating them.
  if (pixels == 0 || pixels > kMaxImagePixels || pixels > size * 1032 * 8)
    png_error(png, "image size empty, too large for the file, or over the reader's limit of 2^27 px");
  out->samples = static_cast<uint8_t*>(std::malloc(row * out->height));
  if (!out->samples) png_error(png, "out of memory");
  for (int pass = 0; pass < passes; ++pass)  // an interlaced file fills each row over its passes
    for (uint32_t y = 0; y < out->height; ++y) png_read_row(png, out->samples + y * row, nullptr);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

}  // namespace

void write_png(const std::filesystem::path& path, const Channel& image) {
  const std::string where = path.string();
  if (image.holds<uint8_t>()) {
    const std::span<const uint8_t> v = image.values<uint8_t>();
    return write_png(path, std::vector<uint8_t>(v.begin(), v.end()), image.width, image.height, image.components);
  }
  if (!image.holds<uint16_t>())
    throw Error(std::string("PNG holds uint8 or uint16 channels; channel '") + image.name + "' is " +
                    element_type_name(image.type()),
                where);
  if (image.width == 0 || image.height == 0) throw Error("cannot write an empty PNG", where);
  if (image.components < 1 || image.components > 4)
    throw Error("PNG needs 1 to 4 channels per pixel, got " + std::to_string(image.components), where);
  if (image.width > uint32_t(INT32_MAX) / 8 || image.height > uint32_t(INT32_MAX))
    throw Error("image too large for PNG", where);
  image.check_shape();
  PngFailure failure;
  if (!write_png16_c(where.c_str(), image.values<uint16_t>().data(), image.width, image.height, image.components,
                     &failure))
    throw Error(std::string("cannot write PNG: ") + failure.message, where);
}

Channel read_png(const std::filesystem::path& path) {
  const std::string where = path.string();
  const std::vector<uint8_t> bytes = read_bytes(path);
  if (bytes.size() < 8 || !std::equal(kPngSignature, kPngSignature + 8, bytes.begin()))
    throw Error("not a PNG file (unknown signature)", where);
  PngPixels px{};
  PngFailure failure;
  if (!decode_png_c(bytes.data(), bytes.size(), &px, &failure))
    throw Error(std::string("cannot read PNG: ") + failure.message, where);
  const std::unique_ptr<uint8_t, decltype(&std::free)> samples(px.samples, &std::free);
  const size_t n = size_t(px.width) * px.height * px.components;
  if (px.bit_depth == 16) {
    const auto* s = reinterpret_cast<const uint16_t*>(samples.get());
    return Channel("", px.width, px.height, px.components, std::vector<uint16_t>(s, s + n), "1");
  }
  return Channel("", px.width, px.height, px.components, std::vector<uint8_t>(samples.get(), samples.get() + n), "1");
}

Rgb8Image read_rgb8(const std::filesystem::path& path) { return decode_rgb8(read_bytes(path), path.string()); }

namespace {

bool png_signature(std::string_view b) {
  return b.size() >= 8 &&
         std::equal(kPngSignature, kPngSignature + 8, b.begin(), [](uint8_t p, char c) { return p == uint8_t(c); });
}

bool jpeg_signature(std::string_view b) {
  return b.size() >= 3 && uint8_t(b[0]) == 0xFF && uint8_t(b[1]) == 0xD8 && uint8_t(b[2]) == 0xFF;
}

}  // namespace

bool png_or_jpeg(std::string_view first_bytes) { return png_signature(first_bytes) || jpeg_signature(first_bytes); }

Rgb8Image decode_rgb8(const std::vector<uint8_t>& bytes, const std::string& where) {
  const std::string_view head(reinterpret_cast<const char*>(bytes.data()), std::min<size_t>(bytes.size(), 8));
  if (png_signature(head)) return decode_png(bytes, where);
  if (jpeg_signature(head)) return decode_jpeg(bytes, where);
  throw Error("not a PNG or JPEG file (unknown signature)", where);
}

std::vector<uint8_t> range_to_gray8(const Channel& range, float max_range) {
  const std::string where = "range_to_gray8";
  if (!(max_range > 0.0f) || !std::isfinite(max_range))
    throw Error("max_range must be positive and finite, got " + std::to_string(max_range), where);
  if (range.components != 1)
    throw Error("channel '" + range.name + "' has " + std::to_string(range.components) +
                    " components; a range image has 1",
                where);
  if (!range.holds<float>()) throw Error("channel '" + range.name + "' is not float32", where);
  if (range.size() != size_t(range.width) * range.height)
    throw Error("channel '" + range.name + "' has " + std::to_string(range.size()) + " values for " +
                    std::to_string(range.width) + " x " + std::to_string(range.height) + " pixels",
                where);
  const std::span<const float> values = range.floats();
  std::vector<uint8_t> gray(values.size(), 0);
  for (size_t i = 0; i < gray.size(); ++i) {
    const float r = values[i];
    if (!std::isfinite(r) || r < 0.0f) continue;
    const float closeness = 1.0f - std::min(r, max_range) / max_range;
    gray[i] = static_cast<uint8_t>(1 + std::lround(254.0f * closeness));
  }
  return gray;
}

}  // namespace sensorcl
