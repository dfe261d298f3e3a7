// The image filters of sensors/camera_filters.hpp: device filters over
// kernels/image.cl, the JPEG round trip and the 8-bit conversions.
#include "sensorcl/sensors/camera_filters.hpp"

#include <algorithm>
#include <cmath>
#include <csetjmp>
#include <cstdio>
#include <cstdlib>
#include <map>
#include <sstream>

#include <jpeglib.h>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/channel_transfer.hpp"

namespace sensorcl {

namespace {

constexpr uint32_t kMaxSize = 65536;
constexpr size_t kGroup = 64;

cl::NDRange global_for(size_t n) { return cl::NDRange((n + kGroup - 1) / kGroup * kGroup); }

std::string num(double v) {
  std::ostringstream s;
  s << v;
  return s.str();
}

float checked_sigma(double sigma, const char* what, const char* filter) {
  if (!std::isfinite(sigma) || sigma < 0 || sigma > 1e6)
    throw Error(std::string(what) + " must be finite and >= 0, got " + num(sigma), filter);
  return static_cast<float>(sigma);
}

uint32_t checked_stage(uint32_t stage, const char* filter) {
  if (stage > 0xFFFF) throw Error("stage must be 0..65535, got " + std::to_string(stage), filter);
  return stage;
}

uint8_t to_byte(float v) {
  if (!(v > 0.0f)) return 0;  // NaN too
  if (v >= 1.0f) return 255;
  return static_cast<uint8_t>(std::lround(v * 255.0f));
}

}  // namespace

// --- ImageDeviceFilter ---------------------------------------------------------

DeviceChannel& ImageDeviceFilter::target(DeviceFrame& frame) const {
  DeviceChannel* c = frame.find(channel_);
  if (!c) fail("the frame has no channel '" + channel_ + "'");
  if (c->size() == 0) fail("channel '" + channel_ + "' is empty");
  if (c->size() > 0xFFFFFFFFull) fail("channel '" + channel_ + "' has more than 2^32 values");
  return *c;
}

// One kernel object per (device, kernel name): a filter may serve sensors
// on several devices.
struct ImageDeviceFilter::DeviceState {
  std::map<std::pair<Device*, std::string>, cl::Kernel> kernels;

  cl::Kernel& kernel(Device& dev, const char* name) {
    auto key = std::make_pair(&dev, std::string(name));
    auto it = kernels.find(key);
    // SCL_PACKET: pixels per work-item of the noise kernel (kernels/image.cl).
    if (it == kernels.end())
      it = kernels.emplace(key, dev.kernel("image.cl", name, "-DSCL_PACKET=" + std::to_string(dev.packet_width()))).first;
    return it->second;
  }
};

ImageDeviceFilter::ImageDeviceFilter(std::string channel)
    : device_(std::make_unique<DeviceState>()), channel_(std::move(channel)) {}

ImageDeviceFilter::~ImageDeviceFilter() = default;

void ImageDeviceFilter::fail(const std::string& what) const { throw Error(what, name()); }

// --- BoxDownsample ---------------------------------------------------------------

BoxDownsample::BoxDownsample(uint32_t factor, std::string channel)
    : ImageDeviceFilter(std::move(channel)), factor_(factor) {
  if (factor == 0 || factor > 256) throw Error("factor must be 1..256, got " + std::to_string(factor), "box downsample");
}

std::string BoxDownsample::name() const { return "box downsample x" + std::to_string(factor_); }

void BoxDownsample::enqueue(DeviceFrame& frame, const FilterContext& ctx) {
  DeviceChannel& c = target(frame);
  if (factor_ == 1) return;
  if (c.width % factor_ || c.height % factor_)
    fail("channel '" + channel() + "' is " + std::to_string(c.width) + "x" + std::to_string(c.height) +
         ", not divisible by " + std::to_string(factor_));
  Device& dev = *ctx.device;
  const uint32_t w = c.width / factor_, h = c.height / factor_;
  cl::Buffer out(dev.context(), CL_MEM_READ_WRITE, size_t(w) * h * c.components * sizeof(float));
  {
    std::lock_guard lock(mutex_);
    cl::Kernel& k = device_->kernel(dev, "image_box_downsample");
    set_kernel_args(k, 0, c.buffer, out, cl_uint(c.width), cl_uint(w), cl_uint(h), cl_uint(c.components),
                    cl_uint(factor_), 1.0f / float(factor_ * factor_));
    dev.launch("box downsample", k, global_for(size_t(w) * h), cl::NDRange(kGroup));
  }
  c.buffer = out;  // the old buffer is released once the launch is done with it
  c.width = w;
  c.height = h;
}

// --- Resize ----------------------------------------------------------------------

Resize::Resize(uint32_t width, uint32_t height, std::string channel)
    : ImageDeviceFilter(std::move(channel)), width_(width), height_(height) {
  if (width == 0 || height == 0 || width > kMaxSize || height > kMaxSize)
    throw Error("size must be 1..65536 x 1..65536, got " + std::to_string(width) + "x" + std::to_string(height),
                "resize");
}

std::string Resize::name() const { return "resize " + std::to_string(width_) + "x" + std::to_string(height_); }

void Resize::enqueue(DeviceFrame& frame, const FilterContext& ctx) {
  DeviceChannel& c = target(frame);
  if (c.width == width_ && c.height == height_) return;
  Device& dev = *ctx.device;
  cl::Buffer out(dev.context(), CL_MEM_READ_WRITE, size_t(width_) * height_ * c.components * sizeof(float));
  {
    std::lock_guard lock(mutex_);
    cl::Kernel& k = device_->kernel(dev, "image_resize_bilinear");
    set_kernel_args(k, 0, c.buffer, out, cl_uint(c.width), cl_uint(c.height), cl_uint(width_), cl_uint(height_),
                    cl_uint(c.components), float(double(c.width) / width_), float(double(c.height) / height_));
    dev.launch("resize", k, global_for(size_t(width_) * height_), cl::NDRange(kGroup));
  }
  c.buffer = out;
  c.width = width_;
  c.height = height_;
}

// --- Noise -----------------------------------------------------------------------

namespace {

// A noise filter's draw: variance s2sq + s1sq max(v, 0), keyed by draw_base.
struct NoisePass {
  float s1sq = 0, s2sq = 0;
  uint32_t draw_base = 0;
  const char* label = "";
};

// The encoding a noise pass applies after the noise (kernels/image.cl
// SCL_ENCODE_*): none, Gamma's or SrgbEncode's.
enum class Encoding : cl_uint { None = 0, Gamma = 1, Srgb = 2 };
struct EncodePass {
  Encoding encoding = Encoding::None;
  float inv_gamma = 1.0f;
};

// The components an encoding treats as colour (kernels/image.cl): Gamma
// every value, sRGB all but a 4th (alpha) component.
std::pair<cl_uint, cl_uint> encoded_components(const DeviceChannel& c, const EncodePass& encode) {
  if (encode.encoding != Encoding::Srgb) return {1, 1};
  return {c.components, c.components == 4 ? 3 : c.components};
}

void enqueue_encode(Device& dev, cl::Kernel& k, DeviceChannel& c, const EncodePass& encode, const char* label) {
  const auto [comps, colour_comps] = encoded_components(c, encode);
  set_kernel_args(k, 0, c.buffer, cl_uint(c.size()), cl_uint(encode.encoding), encode.inv_gamma, comps, colour_comps);
  const size_t width = dev.packet_width();  // values per work-item
  dev.launch(label, k, global_for((c.size() + width - 1) / width), cl::NDRange(kGroup));
}

void enqueue_noise(Device& dev, cl::Kernel& k, DeviceChannel& c, const NoisePass& noise, const EncodePass& encode,
                   const FilterContext& ctx, const char* label) {
  const size_t count = c.size();
  const auto [comps, colour_comps] = encoded_components(c, encode);
  set_kernel_args(k, 0, c.buffer, cl_uint(count), noise.s1sq, noise.s2sq, cl_ulong(ctx.stream), cl_ulong(ctx.frame),
                  cl_uint(noise.draw_base), cl_uint(encode.encoding), encode.inv_gamma, comps, colour_comps);
  // 16 Philox elements per 64 values (kernels/image.cl), packet_width of them per work-item.
  const size_t elements = (count + 63) / 64 * 16, width = dev.packet_width();
  dev.launch(label, k, global_for(elements / width), cl::NDRange(kGroup));
}

NoisePass gaussian_pass(float sigma, uint32_t stage) {
  return {0.0f, sigma * sigma, noise_draw_base(kGaussianNoiseKind, stage), "gaussian noise"};
}

NoisePass pixel_dependent_pass(float sigma1, float sigma2, uint32_t stage) {
  return {sigma1 * sigma1, sigma2 * sigma2, noise_draw_base(kPixelDependentNoiseKind, stage), "pixel-dependent noise"};
}

// A noise filter and the encoding after it in one pass (fused_with).
class NoiseThenEncode final : public ImageDeviceFilter {
public:
  NoiseThenEncode(std::string channel, std::string name, NoisePass noise, EncodePass encode)
      : ImageDeviceFilter(std::move(channel)), name_(std::move(name)), noise_(noise), encode_(encode) {
    label_ = std::string(noise.label).append(encode.encoding == Encoding::Srgb ? " + srgb encode" : " + gamma");
  }
  std::string name() const override { return name_; }
  void enqueue(DeviceFrame& frame, const FilterContext& ctx) override {
    DeviceChannel& c = target(frame);
    if (c.components > 1024) fail("more than 1024 components");
    std::lock_guard lock(mutex_);
    enqueue_noise(*ctx.device, device_->kernel(*ctx.device, "image_noise"), c, noise_, encode_, ctx, label_.c_str());
  }

private:
  std::string name_, label_;
  NoisePass noise_;
  EncodePass encode_;
};

// The fused filter of a noise filter (`self`, pass `noise`) and `next`, or
// null: only an encoding on the same channel fuses, and only real noise.
std::shared_ptr<DeviceFilter> fuse_noise(const ImageDeviceFilter& self, const NoisePass& noise,
                                         const DeviceFilter& next) {
  if (noise.s1sq == 0.0f && noise.s2sq == 0.0f) return nullptr;
  EncodePass encode;
  const auto* image = dynamic_cast<const ImageDeviceFilter*>(&next);
  if (!image || image->channel() != self.channel()) return nullptr;
  if (dynamic_cast<const SrgbEncode*>(&next)) encode.encoding = Encoding::Srgb;
  else if (const auto* g = dynamic_cast<const Gamma*>(&next)) encode = {Encoding::Gamma, 1.0f / g->gamma()};
  else return nullptr;
  return std::make_shared<NoiseThenEncode>(self.channel(), self.name() + " + " + next.name(), noise, encode);
}

}  // namespace

GaussianNoise::GaussianNoise(double sigma, std::string channel, uint32_t stage)
    : ImageDeviceFilter(std::move(channel)),
      sigma_(checked_sigma(sigma, "sigma", "gaussian noise")),
      stage_(checked_stage(stage, "gaussian noise")) {}

std::string GaussianNoise::name() const { return "gaussian noise sigma=" + num(sigma_); }

void GaussianNoise::enqueue(DeviceFrame& frame, const FilterContext& ctx) {
  DeviceChannel& c = target(frame);
  if (c.components > 1024) fail("more than 1024 components");
  if (sigma_ == 0.0f) return;
  std::lock_guard lock(mutex_);
  const NoisePass noise = gaussian_pass(sigma_, stage_);
  enqueue_noise(*ctx.device, device_->kernel(*ctx.device, "image_noise"), c, noise, {}, ctx, noise.label);
}

std::shared_ptr<DeviceFilter> GaussianNoise::fused_with(const DeviceFilter& next) const {
  return fuse_noise(*this, gaussian_pass(sigma_, stage_), next);
}

PixelDependentNoise::PixelDependentNoise(double sigma1, double sigma2, std::string channel, uint32_t stage)
    : ImageDeviceFilter(std::move(channel)),
      sigma1_(checked_sigma(sigma1, "sigma1", "pixel-dependent noise")),
      sigma2_(checked_sigma(sigma2, "sigma2", "pixel-dependent noise")),
      stage_(checked_stage(stage, "pixel-dependent noise")) {}

std::string PixelDependentNoise::name() const {
  return "pixel-dependent noise sigma1=" + num(sigma1_) + " sigma2=" + num(sigma2_);
}

void PixelDependentNoise::enqueue(DeviceFrame& frame, const FilterContext& ctx) {
  DeviceChannel& c = target(frame);
  if (c.components > 1024) fail("more than 1024 components");
  if (sigma1_ == 0.0f && sigma2_ == 0.0f) return;
  std::lock_guard lock(mutex_);
  const NoisePass noise = pixel_dependent_pass(sigma1_, sigma2_, stage_);
  enqueue_noise(*ctx.device, device_->kernel(*ctx.device, "image_noise"), c, noise, {}, ctx, noise.label);
}

std::shared_ptr<DeviceFilter> PixelDependentNoise::fused_with(const DeviceFilter& next) const {
  return fuse_noise(*this, pixel_dependent_pass(sigma1_, sigma2_, stage_), next);
}

// --- Encodings -------------------------------------------------------------------

Gamma::Gamma(double gamma, std::string channel) : ImageDeviceFilter(std::move(channel)), gamma_(float(gamma)) {
  if (!std::isfinite(gamma) || gamma <= 0 || gamma > 100) throw Error("gamma must be in (0, 100], got " + num(gamma), "gamma");
}

std::string Gamma::name() const { return "gamma " + num(gamma_); }

void Gamma::enqueue(DeviceFrame& frame, const FilterContext& ctx) {
  DeviceChannel& c = target(frame);
  std::lock_guard lock(mutex_);
  enqueue_encode(*ctx.device, device_->kernel(*ctx.device, "image_encode"), c, {Encoding::Gamma, 1.0f / gamma_},
                 "gamma");
}

SrgbEncode::SrgbEncode(std::string channel) : ImageDeviceFilter(std::move(channel)) {}

void SrgbEncode::enqueue(DeviceFrame& frame, const FilterContext& ctx) {
  DeviceChannel& c = target(frame);
  std::lock_guard lock(mutex_);
  enqueue_encode(*ctx.device, device_->kernel(*ctx.device, "image_encode"), c, {Encoding::Srgb, 1.0f},
                 "srgb encode");
}

Grayscale::Grayscale(std::string channel) : ImageDeviceFilter(std::move(channel)) {}

void Grayscale::enqueue(DeviceFrame& frame, const FilterContext& ctx) {
  DeviceChannel& c = target(frame);
  if (c.components == 1) return;
  if (c.components != 3 && c.components != 4)
    fail("channel '" + channel() + "' has " + std::to_string(c.components) + " components (needs 1, 3 or 4)");
  Device& dev = *ctx.device;
  const size_t pixels = size_t(c.width) * c.height;
  cl::Buffer out(dev.context(), CL_MEM_READ_WRITE, pixels * sizeof(float));
  {
    std::lock_guard lock(mutex_);
    cl::Kernel& k = device_->kernel(dev, "image_grayscale");
    set_kernel_args(k, 0, c.buffer, out, cl_uint(pixels), cl_uint(c.components), 0.2126f, 0.7152f, 0.0722f);
    dev.launch("grayscale", k, global_for(pixels), cl::NDRange(kGroup));
  }
  c.buffer = out;
  c.components = 1;
}

// --- JPEG ------------------------------------------------------------------------

namespace {

struct JpegError {
  jpeg_error_mgr mgr;
  std::jmp_buf jump;
  char message[JMSG_LENGTH_MAX];
};

void jpeg_error_exit(j_common_ptr info) {
  auto* err = reinterpret_cast<JpegError*>(info->err);
  (*info->err->format_message)(info, err->message);
  std::longjmp(err->jump, 1);
}

void jpeg_silent(j_common_ptr, int) {}

// Encode then decode; false (with err->message) on a libjpeg error. Plain C
// data only between setjmp and longjmp.
bool jpeg_round_trip_c(const uint8_t* in, uint8_t* out, uint32_t width, uint32_t height, int components,
                       int quality, JpegError* err) {
  jpeg_compress_struct cinfo;
  jpeg_decompress_struct dinfo;
  unsigned char* mem = nullptr;
  unsigned long mem_size = 0;
  bool compress_made = false, decompress_made = false;
  cinfo.err = jpeg_std_error(&err->mgr);
  err->mgr.error_exit = jpeg_error_exit;
  err->mgr.emit_message = jpeg_silent;
  if (setjmp(err->jump)) {
    if (compress_made) jpeg_destroy_compress(&cinfo);
    if (decompress_made) jpeg_destroy_decompress(&dinfo);
    std::free(mem);
    return false;
  }
  jpeg_create_compress(&cinfo);
  compress_made = true;
  jpeg_mem_dest(&cinfo, &mem, &mem_size);
  cinfo.image_width = width;
  cinfo.image_height = height;
  cinfo.input_components = components;
  cinfo.in_color_space = components == 1 ? JCS_GRAYSCALE : JCS_RGB;
  jpeg_set_defaults(&cinfo);
  jpeg_set_quality(&cinfo, quality, TRUE);
  jpeg_start_compress(&cinfo, TRUE);
  const size_t stride = size_t(width) * components;
  while (cinfo.next_scanline < cinfo.image_height) {
    JSAMPROW row = const_cast<JSAMPROW>(in + cinfo.next_scanline * stride);
    jpeg_write_scanlines(&cinfo, &row, 1);
  }
  jpeg_finish_compress(&cinfo);
  jpeg_destroy_compress(&cinfo);
  compress_made = false;

  dinfo.err = &err->mgr;
  jpeg_create_decompress(&dinfo);
  decompress_made = true;
  jpeg_mem_src(&dinfo, mem, mem_size);
  jpeg_read_header(&dinfo, TRUE);
  dinfo.out_color_space = components == 1 ? JCS_GRAYSCALE : JCS_RGB;
  dinfo.dct_method = JDCT_ISLOW;  // the same bytes on every machine
  jpeg_start_decompress(&dinfo);
  if (dinfo.output_width != width || dinfo.output_height != height || dinfo.output_components != components) {
    std::snprintf(err->message, sizeof err->message, "decoded image has another size");
    jpeg_destroy_decompress(&dinfo);
    std::free(mem);
    return false;
  }
  while (dinfo.output_scanline < dinfo.output_height) {
    JSAMPROW row = out + dinfo.output_scanline * stride;
    jpeg_read_scanlines(&dinfo, &row, 1);
  }
  jpeg_finish_decompress(&dinfo);
  jpeg_destroy_decompress(&dinfo);
  std::free(mem);
  return true;
}

}  // namespace

std::vector<uint8_t> jpeg_round_trip(const std::vector<uint8_t>& pixels, uint32_t width, uint32_t height,
                                     uint32_t components, int quality) {
  if (quality < 1 || quality > 100) throw Error("quality must be 1..100, got " + std::to_string(quality), "jpeg");
  if (components != 1 && components != 3)
    throw Error("JPEG needs 1 or 3 components, got " + std::to_string(components), "jpeg");
  if (width == 0 || height == 0 || width > 65500 || height > 65500)
    throw Error("image size " + std::to_string(width) + "x" + std::to_string(height) + " not 1..65500", "jpeg");
  if (pixels.size() != size_t(width) * height * components) throw Error("pixel count does not match the size", "jpeg");
  std::vector<uint8_t> out(pixels.size());
  JpegError err{};
  if (!jpeg_round_trip_c(pixels.data(), out.data(), width, height, int(components), quality, &err))
    throw Error(std::string("libjpeg: ") + err.message, "jpeg");
  return out;
}

JpegArtifacts::JpegArtifacts(int quality, std::string channel) : quality_(quality), channel_(std::move(channel)) {
  if (quality < 1 || quality > 100) throw Error("quality must be 1..100, got " + std::to_string(quality), "jpeg artifacts");
}

std::string JpegArtifacts::name() const { return "jpeg artifacts q" + std::to_string(quality_); }

void JpegArtifacts::apply(Frame& frame, const FilterContext&) {
  Channel* c = nullptr;
  for (auto& ch : frame.channels)
    if (ch.name == channel_) c = &ch;
  if (!c) throw Error("the frame has no channel '" + channel_ + "'", name());
  const uint32_t n = c->components;
  if (n != 1 && n != 3 && n != 4)
    throw Error("channel '" + channel_ + "' has " + std::to_string(n) + " components (needs 1, 3 or 4)", name());
  const uint32_t jc = n == 1 ? 1 : 3;
  const size_t pixels = size_t(c->width) * c->height;
  if (!c->holds<float>()) throw Error("channel '" + channel_ + "' is not float32", name());
  if (c->size() != pixels * n) throw Error("channel '" + channel_ + "' has the wrong value count", name());
  const std::span<float> v = c->floats();
  std::vector<uint8_t> bytes(pixels * jc);
  for (size_t p = 0; p < pixels; ++p)
    for (uint32_t k = 0; k < jc; ++k) bytes[p * jc + k] = to_byte(v[p * n + k]);
  const std::vector<uint8_t> back = jpeg_round_trip(bytes, c->width, c->height, jc, quality_);
  for (size_t p = 0; p < pixels; ++p)
    for (uint32_t k = 0; k < jc; ++k) v[p * n + k] = float(back[p * jc + k]) / 255.0f;
}

// --- RGBA8 -----------------------------------------------------------------------

ToRgba8::ToRgba8(std::string channel, std::string output) : channel_(std::move(channel)), output_(std::move(output)) {
  if (output_.empty()) throw Error("output channel name is empty", "to rgba8");
}

void ToRgba8::apply(Frame& frame, const FilterContext&) {
  const Channel* c = frame.find(channel_);
  if (!c) throw Error("the frame has no channel '" + channel_ + "'", name());
  const uint32_t n = c->components;
  if (n != 1 && n != 3 && n != 4)
    throw Error("channel '" + channel_ + "' has " + std::to_string(n) + " components (needs 1, 3 or 4)", name());
  const size_t pixels = size_t(c->width) * c->height;
  if (!c->holds<float>()) throw Error("channel '" + channel_ + "' is not float32", name());
  if (c->size() != pixels * n) throw Error("channel '" + channel_ + "' has the wrong value count", name());
  Channel out(output_, ElementType::UInt8, c->width, c->height, 4, "1");
  const std::span<const float> in = c->floats();
  const std::span<uint8_t> bytes = out.values<uint8_t>();
  for (size_t p = 0; p < pixels; ++p) {
    const float* v = in.data() + p * n;
    uint8_t* o = bytes.data() + p * 4;
    for (int k = 0; k < 3; ++k) o[k] = to_byte(v[n == 1 ? 0 : k]);
    o[3] = n == 4 ? to_byte(v[3]) : 255;
  }
  for (auto& ch : frame.channels)
    if (ch.name == output_) {
      ch = std::move(out);
      return;
    }
  frame.channels.push_back(std::move(out));
}

std::vector<uint8_t> rgba8_bytes(const Channel& rgba8) {
  if (rgba8.components != 4 || !rgba8.holds<uint8_t>() || rgba8.size() != size_t(rgba8.width) * rgba8.height * 4)
    throw Error("not an rgba8 channel (uint8, 4 components, width x height pixels)", rgba8.name);
  const std::span<const uint8_t> v = rgba8.values<uint8_t>();
  return {v.begin(), v.end()};
}

// --- Writing images ---------------------------------------------------------------

WriteImages::WriteImages(std::filesystem::path dir, CameraInfo info, std::string camera_name, Format format,
                         std::string channel)
    : dir_(std::move(dir)),
      info_(std::move(info)),
      camera_name_(std::move(camera_name)),
      channel_(channel.empty() ? (format == Format::Png ? "rgba8" : "range") : std::move(channel)),
      format_(format) {}

void WriteImages::apply(Frame& frame, const FilterContext&) {
  const Channel* c = frame.find(channel_);
  if (!c) throw Error("the frame has no channel '" + channel_ + "'", name());
  if (c->width != info_.width || c->height != info_.height)
    throw Error("channel '" + channel_ + "' is " + std::to_string(c->width) + " x " + std::to_string(c->height) +
                    " px, the calibration " + std::to_string(info_.width) + " x " + std::to_string(info_.height),
                name());
  if (!info_written_) {
    write_camera_info(dir_, info_, camera_name_);
    info_written_ = true;
  }
  char stem[32];
  std::snprintf(stem, sizeof stem, "%06llu", static_cast<unsigned long long>(frame.sequence));
  if (format_ == Format::Exr) {
    write_exr(dir_ / (std::string(stem) + ".exr"), *c);
    return;
  }
  const std::vector<uint8_t> rgba = rgba8_bytes(*c);
  std::vector<uint8_t> rgb(rgba.size() / 4 * 3);
  for (size_t i = 0, n = rgb.size() / 3; i < n; ++i)
    for (size_t k = 0; k < 3; ++k) rgb[3 * i + k] = rgba[4 * i + k];
  write_png(dir_ / (std::string(stem) + ".png"), rgb, c->width, c->height, 3);
}

// --- Without a sensor ------------------------------------------------------------

DeviceFrame upload(Device& device, const Frame& frame) {
  DeviceFrame out;
  for (const auto& c : frame.channels) {
    if (c.size() != size_t(c.width) * c.height * c.components)
      throw Error("channel '" + c.name + "' has the wrong value count", "upload");
    DeviceChannel d{c.name, c.width, c.height, c.components, {}, c.type(), c.unit};
    std::vector<float> floats = device_values(c);
    if (!floats.empty())
      d.buffer = cl::Buffer(device.context(), CL_MEM_READ_WRITE | CL_MEM_COPY_HOST_PTR, floats.size() * sizeof(float),
                            floats.data());
    out.channels.push_back(std::move(d));
  }
  return out;
}

Frame download(Device& device, const DeviceFrame& frame) {
  Frame out;
  std::vector<ChannelDownload> reads;
  reads.reserve(frame.channels.size());
  for (const auto& d : frame.channels) reads.push_back(enqueue_download(device.queue(), d));
  device.queue().finish();
  for (auto& r : reads) out.channels.push_back(finish_download(std::move(r)));
  return out;
}

void run_device_filters(const std::vector<std::shared_ptr<DeviceFilter>>& filters, DeviceFrame& frame,
                        const FilterContext& ctx) {
  if (!ctx.device) throw Error("the filter context has no device", "run_device_filters");
  for (const auto& f : filters) f->enqueue(frame, ctx);
}

}  // namespace sensorcl
