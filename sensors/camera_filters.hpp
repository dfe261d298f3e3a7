#pragma once
/* Camera filters - the image chain of report Figure 2.3 (antialias, resize,
 * noise, gamma, JPEG, 8-bit output) as filters that work on any image
 * channel: a row-major float image of width x height pixels with
 * `components` interleaved values (default channel "color", linear RGB, 3
 * components). Device filters enqueue kernels of kernels/image.cl on the
 * sensor's device queue (no host round trip); host filters run after
 * download.
 *
 * | filter                       | where  | parameters      | effect                                                  |
 * |------------------------------|--------|-----------------|---------------------------------------------------------|
 * | BoxDownsample(f)             | device | f >= 1          | antialias: mean of each f x f block; size / f (w, h must divide) |
 * | Resize(w, h)                 | device | 1..65536        | bilinear, pixel centres aligned, edges clamped           |
 * | GaussianNoise(sigma)         | device | sigma >= 0      | AWGN: v + sigma z, per pixel and component               |
 * | PixelDependentNoise(s1, s2)  | device | s1, s2 >= 0     | eq. 3.5: v + z sqrt(max(v, 0) s1^2 + s2^2)               |
 * | Gamma(g)                     | device | g > 0           | clamp(v, 0, 1)^(1/g) (display encoding, g = 2.2 typical) |
 * | SrgbEncode()                 | device | -               | sRGB transfer function on clamp(v, 0, 1), v^(1/2.4) as sqrt(sqrt v) cbrt(sqrt v) (within 2e-7 of the exact curve); a 4th (alpha) component only clamped |
 * | Grayscale()                  | device | -               | Rec. 709 weights 0.2126 R + 0.7152 G + 0.0722 B; 3 or 4 components in, 1 out |
 * | JpegArtifacts(q)             | host   | q in 1..100     | libjpeg-turbo encode + decode (4:2:0) of round(255 clamp(v, 0, 1)); back as k / 255 |
 * | ToRgba8()                    | host   | -               | adds channel "rgba8": uint8, 4 components, round(255 clamp(v, 0, 1)) |
 * | WriteImages(dir, info, name) | host   | Png or Exr      | writes frame k as DIR/<k:06d>.png ("rgba8" as RGB) or .exr (a float channel, "range" by default), and DIR/camera_info.yaml once |
 *
 * Noise belongs in linear space, before Gamma/SrgbEncode (report §3.2). The
 * noise filters never clip (a pixel may leave [0, 1]); the encodings and the
 * 8-bit conversions clamp. Zero sigmas launch nothing and change nothing.
 *
 * Fusion: a noise filter followed in the chain by Gamma or SrgbEncode on the
 * same channel becomes one filter, "NOISE + ENCODING" (fused_with, applied
 * by Sensor::add_filter): one kernel reads each value, adds the noise,
 * encodes and writes it back, with the same bytes as the two passes. A
 * noise filter with zero sigmas does not fuse (the encoding runs alone).
 *
 * Randomness: the project's Philox keying (kernels/philox.h) with
 *   (stream, frame) = the FilterContext's, draw = (kind << 24) | (stage << 8),
 *   value i of the channel (pixel-major, component-minor) takes normal
 *   (i / 16) % 4 of the Philox call for element (i / 64) * 16 + i % 16
 * with kind 0xC1 for GaussianNoise and 0xC2 for PixelDependentNoise (0xC3
 * is the Camera's own shutter-time draw, element = pixel). So 64
 * neighbouring values share 16 calls and the kernel reads and writes them
 * as contiguous vectors (kernels/image.cl). So one filter of each
 * kind in a chain never share numbers; two of the same kind need distinct
 * `stage` values (0..65535, constructor argument). Same seed, same device
 * kind: the same bytes; normals may differ in the last ulps between device
 * kinds (philox.h, Box-Muller's log/sin/cos).
 *
 * Size-changing filters (BoxDownsample, Resize, Grayscale) give the channel
 * a new buffer and size; the others work in place. A missing channel, a
 * size that does not divide, or a component count a filter cannot take
 * throws sensorcl::Error naming the filter and channel; bad parameters throw
 * from the constructor.
 *
 * Device filters work on float32 channels (as every device channel is); the
 * host filters JpegArtifacts and ToRgba8 take float32 channels too.
 *
 * Without a sensor (tests, offline processing), upload()/download() move a
 * Frame to and from a device (each channel's type kept, converted as
 * engine/channel_transfer.hpp says), and run_device_filters() enqueues a chain.
 */
#include <cstdint>
#include <filesystem>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "sensorcl/engine/base/export.hpp"
#include "sensorcl/engine/filter.hpp"
#include "sensorcl/sensors/camera_info.hpp"

namespace sensorcl {

// Shared plumbing: the channel to work on, and one kernel object per device
// (a filter may serve sensors on several devices; the lock covers setArg + launch).
class SENSORCL_API ImageDeviceFilter : public DeviceFilter {
public:
  const std::string& channel() const { return channel_; }
  ~ImageDeviceFilter() override;

protected:
  explicit ImageDeviceFilter(std::string channel);
  DeviceChannel& target(DeviceFrame& frame) const;      // throws when missing or empty
  [[noreturn]] void fail(const std::string& what) const;
  struct DeviceState;  // the kernels per (device, name) (camera_filters.cpp); use with mutex_ held
  std::unique_ptr<DeviceState> device_;
  std::mutex mutex_;

private:
  std::string channel_;
};

class SENSORCL_API BoxDownsample : public ImageDeviceFilter {
public:
  explicit BoxDownsample(uint32_t factor, std::string channel = "color");
  std::string name() const override;
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override;
  uint32_t factor() const { return factor_; }

private:
  uint32_t factor_;
};

class SENSORCL_API Resize : public ImageDeviceFilter {
public:
  Resize(uint32_t width, uint32_t height, std::string channel = "color");
  std::string name() const override;
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override;

private:
  uint32_t width_, height_;
};

// Draw-index layout of the noise filters (see the table above).
constexpr uint32_t kGaussianNoiseKind = 0xC1;
constexpr uint32_t kPixelDependentNoiseKind = 0xC2;
constexpr uint32_t noise_draw_base(uint32_t kind, uint32_t stage) { return (kind << 24) | (stage << 8); }

class SENSORCL_API GaussianNoise : public ImageDeviceFilter {
public:
  explicit GaussianNoise(double sigma, std::string channel = "color", uint32_t stage = 0);
  std::string name() const override;
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override;
  std::shared_ptr<DeviceFilter> fused_with(const DeviceFilter& next) const override;

private:
  float sigma_;
  uint32_t stage_;
};

class SENSORCL_API PixelDependentNoise : public ImageDeviceFilter {
public:
  PixelDependentNoise(double sigma1, double sigma2, std::string channel = "color", uint32_t stage = 0);
  std::string name() const override;
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override;
  std::shared_ptr<DeviceFilter> fused_with(const DeviceFilter& next) const override;

private:
  float sigma1_, sigma2_;
  uint32_t stage_;
};

class SENSORCL_API Gamma : public ImageDeviceFilter {
public:
  explicit Gamma(double gamma, std::string channel = "color");
  std::string name() const override;
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override;
  float gamma() const { return gamma_; }

private:
  float gamma_;
};

class SENSORCL_API SrgbEncode : public ImageDeviceFilter {
public:
  explicit SrgbEncode(std::string channel = "color");
  std::string name() const override { return "sRGB encode"; }
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override;
};

class SENSORCL_API Grayscale : public ImageDeviceFilter {
public:
  explicit Grayscale(std::string channel = "color");
  std::string name() const override { return "grayscale"; }
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override;
};

class SENSORCL_API JpegArtifacts : public HostFilter {
public:
  // Channels of 1 (gray) or 3 (RGB) components; a 4th component is kept as is.
  explicit JpegArtifacts(int quality, std::string channel = "color");
  std::string name() const override;
  void apply(Frame& frame, const FilterContext& ctx) override;

private:
  int quality_;
  std::string channel_;
};

class SENSORCL_API ToRgba8 : public HostFilter {
public:
  // From 1 (gray, replicated), 3 (RGB, alpha 255) or 4 (RGBA) components.
  explicit ToRgba8(std::string channel = "color", std::string output = "rgba8");
  std::string name() const override { return "to rgba8"; }
  void apply(Frame& frame, const FilterContext& ctx) override;

private:
  std::string channel_, output_;
};

// An image writer: frame k's channel as DIR/<k:06d>.png (Png: a 4-component
// "rgba8" channel written as 8-bit RGB) or DIR/<k:06d>.exr (Exr: a float
// channel, engine/base/image_io.hpp's layout), and the camera's calibration as
// DIR/camera_info.yaml (sensors/camera_info.hpp) before the first image.
// The directory must exist. A channel whose size is not the calibration's
// (a Resize in the chain) throws Error, as the file would describe other
// pixels; so does a missing channel or a failed write.
class SENSORCL_API WriteImages : public HostFilter {
public:
  enum class Format { Png, Exr };
  WriteImages(std::filesystem::path dir, CameraInfo info, std::string camera_name, Format format = Format::Png,
              std::string channel = "");  // "" = "rgba8" (Png) or "range" (Exr)
  std::string name() const override { return "write images"; }
  void apply(Frame& frame, const FilterContext& ctx) override;

private:
  std::filesystem::path dir_;
  CameraInfo info_;
  std::string camera_name_, channel_;
  Format format_;
  bool info_written_ = false;
};

// Bytes of an "rgba8" channel (uint8, 4 components) for write_png(..., 4);
// sensorcl::Error for any other channel.
SENSORCL_API std::vector<uint8_t> rgba8_bytes(const Channel& rgba8);

// JPEG round trip of interleaved 8-bit pixels (components 1 or 3) at quality
// 1..100; the decoded pixels, same size. Throws sensorcl::Error on failure.
SENSORCL_API std::vector<uint8_t> jpeg_round_trip(const std::vector<uint8_t>& pixels, uint32_t width, uint32_t height,
                                     uint32_t components, int quality);

// Frame <-> device without a sensor: upload copies every channel into a new
// buffer; download reads every channel back (blocking).
SENSORCL_API DeviceFrame upload(Device& device, const Frame& frame);
SENSORCL_API Frame download(Device& device, const DeviceFrame& frame);
SENSORCL_API void run_device_filters(const std::vector<std::shared_ptr<DeviceFilter>>& filters, DeviceFrame& frame,
                        const FilterContext& ctx);

}  // namespace sensorcl
