#pragma once
// Image files for sensor outputs: OpenEXR for float32 and uint32 channels
// (lossless, so a range image reads back bit for bit, +inf and NaN included)
// and PNG for 8- and 16-bit images (uint8, uint16 channels) and previews.
//
//   write_exr(dir / "000042.exr", *frame.find("range"));
//   write_png(dir / "000042.png", range_to_gray8(range, 200.0f), range.width, range.height, 1);
//
// EXR layout written by write_exr: one scan-line image of width x height
// pixels, data window (0, 0)-(width-1, height-1), ZIP compression (lossless),
// every channel 32-bit FLOAT for a float32 Channel, 32-bit UINT for a uint32
// one (ids); uint8, uint16 and float64 Channels are refused (no lossless
// EXR type for float64; 8/16-bit images go to PNG). A Channel's components
// become EXR channels:
//
// | components | EXR channels                          |
// |------------|---------------------------------------|
// | 1          | "Y"                                   |
// | 3          | "R", "G", "B"                         |
// | 4          | "R", "G", "B", "A"                    |
// | other n    | "C0", "C1", ... "C<n-1>"              |
//
// A 1-component image is "Y" (luminance), not "Z": EXR's "Z" means depth
// along the view axis, while a range image holds the distance along each
// pixel's ray; "Y" also makes every viewer show it as a gray image. The
// Channel's own name ("range") is kept in the string attribute
// "sensorclChannel"; its unit is not written (read_exr gives an empty unit).
// No timestamps or other varying metadata are written, so the same Channel
// always gives the same bytes.
//
// Every failure (cannot open, not an EXR, wrong sizes, libpng error) throws
// sensorcl::Error with the file's path as where().
#include <cstdint>
#include <filesystem>
#include <vector>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/base/channel.hpp"

namespace sensorcl {

// Writes `channel` (float32 or uint32; width, height >= 1, size() == width *
// height * components, components >= 1) as described above. Overwrites the file.
SENSORCL_API void write_exr(const std::filesystem::path& path, const Channel& channel);

// Reads an EXR image back into a Channel: the channel sets of the table above
// give their component counts (in that order); any other file with exactly
// one channel (a "Z" depth image from another tool, say) gives 1 component.
// Type: uint32 when every EXR channel is UINT (what write_exr writes for
// uint32), else float32 (FLOAT as is, HALF and a mix with UINT converted
// to float). name is the
// "sensorclChannel" attribute, empty when the file has none. Files with any
// other channel set, or tiled/deep/multi-part files OpenEXR cannot read as
// one flat image, throw.
SENSORCL_API Channel read_exr(const std::filesystem::path& path);

// An 8-bit PNG of width x height pixels, rows top to bottom, `channels`
// interleaved bytes per pixel: 1 gray, 2 gray + alpha, 3 RGB, 4 RGBA.
// pixels.size() must be width * height * channels. Deterministic bytes.
SENSORCL_API void write_png(const std::filesystem::path& path, const std::vector<uint8_t>& pixels, uint32_t width,
               uint32_t height, uint32_t channels);

// A uint8 Channel as write_png above does (same bytes); a uint16 Channel as
// a 16-bit PNG (libpng, samples as stored, no gAMA: what you write is what
// read_png gives back). 1 to 4 components as above; any other type throws.
SENSORCL_API void write_png(const std::filesystem::path& path, const Channel& image);

// Reads a PNG as it is stored into a typed Channel: 8-bit files give uint8,
// 16-bit files uint16, components 1 gray, 2 gray + alpha, 3 RGB, 4 RGBA (a
// palette becomes RGB, a tRNS chunk an alpha component, gray of 1, 2 or 4
// bits scaled to 8-bit 0..255). No gamma or colour conversion. name is
// empty, unit "1". Anything but a readable PNG throws sensorcl::Error.
SENSORCL_API Channel read_png(const std::filesystem::path& path);

// An 8-bit RGB image as a file stores it (sRGB-encoded for PNG and JPEG).
struct SENSORCL_API Rgb8Image {
  uint32_t width = 0, height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3, rows top to bottom
};

// For textures: reads a PNG (any bit depth and colour type, via libpng;
// 16-bit samples are reduced to 8-bit sRGB, gray expanded, alpha dropped) or a baseline or
// progressive JPEG (libjpeg-turbo; gray expanded), recognised by the file's
// signature, not its extension. A missing, unreadable, truncated or corrupt
// file, any other format, and CMYK JPEGs throw sensorcl::Error with the path.
SENSORCL_API Rgb8Image read_rgb8(const std::filesystem::path& path);
// Whether bytes begin with a PNG or a JPEG signature (what read_rgb8 decodes).
SENSORCL_API bool png_or_jpeg(std::string_view first_bytes);
// The same from a file's bytes in memory (textures embedded in glTF and FBX files);
// errors name `where`.
SENSORCL_API Rgb8Image decode_rgb8(const std::vector<uint8_t>& bytes, const std::string& where);

// An 8-bit preview of a 1-component float32 range image (max_range > 0, finite):
// a finite range r >= 0 maps to 1 + round(254 * (1 - min(r, max_range) /
// max_range)) - 255 at the sensor, 1 at max_range and beyond - and anything
// else (+inf = no return, NaN, negative) to 0, black. So near is bright and
// black always means "nothing seen".
SENSORCL_API std::vector<uint8_t> range_to_gray8(const Channel& range, float max_range);

}  // namespace sensorcl
