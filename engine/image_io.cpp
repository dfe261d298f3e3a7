#include "engine/image_io.hpp"

#include <algorithm>
#include <cmath>
#include <exception>
#include <string>

#include <ImfChannelList.h>
#include <ImfFrameBuffer.h>
#include <ImfHeader.h>
#include <ImfInputFile.h>
#include <ImfOutputFile.h>
#include <ImfStringAttribute.h>
#include <png.h>

#include "engine/error.hpp"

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
  const size_t expected = size_t(channel.width) * channel.height * channel.components;
  if (channel.values.size() != expected)
    throw Error("channel '" + channel.name + "' has " + std::to_string(channel.values.size()) + " values, " +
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
    for (const auto& n : names) header.channels().insert(n, Imf::Channel(Imf::FLOAT));

    Imf::FrameBuffer buffer;
    const size_t x_stride = sizeof(float) * channel.components, y_stride = x_stride * channel.width;
    // OpenEXR only reads through the slices; the cast drops const for its API.
    char* base = reinterpret_cast<char*>(const_cast<float*>(channel.values.data()));
    for (uint32_t c = 0; c < channel.components; ++c)
      buffer.insert(names[c], Imf::Slice(Imf::FLOAT, base + c * sizeof(float), x_stride, y_stride));

    Imf::OutputFile file(where.c_str(), header);
    file.setFrameBuffer(buffer);
    file.writePixels(static_cast<int>(channel.height));
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(std::string("cannot write OpenEXR file: ") + e.what(), where);
  }
}

Channel read_exr(const std::filesystem::path& path) {
  const std::string where = path.string();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec)) throw Error("no such file", where);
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

    Channel out;
    if (const auto* name = header.findTypedAttribute<Imf::StringAttribute>(kNameAttribute)) out.name = name->value();
    out.width = static_cast<uint32_t>(width);
    out.height = static_cast<uint32_t>(height);
    out.components = static_cast<uint32_t>(names.size());
    out.values.assign(size_t(width) * size_t(height) * out.components, 0.0f);

    Imf::FrameBuffer buffer;
    const size_t x_stride = sizeof(float) * out.components, y_stride = x_stride * size_t(width);
    for (uint32_t c = 0; c < out.components; ++c)
      buffer.insert(names[c], Imf::Slice::Make(Imf::FLOAT, out.values.data() + c, window, x_stride, y_stride));
    file.setFrameBuffer(buffer);
    file.readPixels(window.min.y, window.max.y);
    return out;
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

std::vector<uint8_t> range_to_gray8(const Channel& range, float max_range) {
  const std::string where = "range_to_gray8";
  if (!(max_range > 0.0f) || !std::isfinite(max_range))
    throw Error("max_range must be positive and finite, got " + std::to_string(max_range), where);
  if (range.components != 1)
    throw Error("channel '" + range.name + "' has " + std::to_string(range.components) +
                    " components; a range image has 1",
                where);
  if (range.values.size() != size_t(range.width) * range.height)
    throw Error("channel '" + range.name + "' has " + std::to_string(range.values.size()) + " values for " +
                    std::to_string(range.width) + " x " + std::to_string(range.height) + " pixels",
                where);
  std::vector<uint8_t> gray(range.values.size(), 0);
  for (size_t i = 0; i < gray.size(); ++i) {
    const float r = range.values[i];
    if (!std::isfinite(r) || r < 0.0f) continue;
    const float closeness = 1.0f - std::min(r, max_range) / max_range;
    gray[i] = static_cast<uint8_t>(1 + std::lround(254.0f * closeness));
  }
  return gray;
}

}  // namespace sensorcl
