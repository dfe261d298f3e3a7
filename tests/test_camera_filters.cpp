// Camera filter chain of report Figure 2.3 (sensors/camera_filters.hpp), run
// on the test device without a sensor: upload a known image, enqueue the
// filters, read back.
#include <doctest/doctest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>
#include <vector>

#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/kernels/philox.h"
#include "sensorcl/scene/procedural.hpp"
#include "sensorcl/sensors/camera.hpp"
#include "sensorcl/sensors/camera_filters.hpp"
#include "tests/support.hpp"

using namespace sensorcl;

namespace {

Frame image(uint32_t w, uint32_t h, uint32_t comps, float (*f)(uint32_t x, uint32_t y, uint32_t c),
            const std::string& name = "color") {
  Frame frame;
  Channel c{name, w, h, comps, std::vector<float>(size_t(w) * h * comps)};
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x)
      for (uint32_t k = 0; k < comps; ++k) c.floats()[(size_t(y) * w + x) * comps + k] = f(x, y, k);
  frame.channels.push_back(std::move(c));
  return frame;
}

FilterContext context(uint64_t stream = 7, uint64_t frame = 3) {
  FilterContext ctx;
  ctx.device = &test::device();
  ctx.stream = stream;
  ctx.frame = frame;
  return ctx;
}

Channel run(const Frame& in, std::vector<std::shared_ptr<DeviceFilter>> filters, const FilterContext& ctx = context(),
            const std::string& name = "color") {
  DeviceFrame d = upload(test::device(), in);
  run_device_filters(filters, d, ctx);
  Frame out = download(test::device(), d);
  REQUIRE(out.find(name));
  return *out.find(name);
}

float constant(float v) { return v; }

struct Stats {
  double mean = 0, var = 0;
  size_t n = 0;
};
Stats noise_stats(const Channel& noisy, const Frame& clean) {
  const auto& ref = clean.channels[0].floats();
  Stats s;
  double sum = 0, sum2 = 0;
  for (size_t i = 0; i < ref.size(); ++i) {
    const double e = double(noisy.floats()[i]) - ref[i];
    sum += e;
    sum2 += e * e;
  }
  s.n = ref.size();
  s.mean = sum / s.n;
  s.var = sum2 / s.n - s.mean * s.mean;
  return s;
}

double psnr(std::span<const float> a, std::span<const float> b) {
  double se = 0;
  for (size_t i = 0; i < a.size(); ++i) se += (double(a[i]) - b[i]) * (double(a[i]) - b[i]);
  const double mse = se / a.size();
  return 10.0 * std::log10(1.0 / mse);
}

// Stands in for the camera renderer: a supersampled linear RGB gradient
// ("color", 2x the output size), uploaded as the generating stage.
class GradientSensor : public RayTracedSensor {
public:
  GradientSensor(std::string name, Mount mount, SensorTiming timing, uint32_t w, uint32_t h)
      : RayTracedSensor(std::move(name), mount, timing), image_(image(w, h, 3, [](uint32_t x, uint32_t y, uint32_t c) {
          return float((x + 3 * y + 17 * c) % 64) / 63.0f;
        })) {}
  uint64_t rays_per_frame() const override { return image_.channels[0].floats().size() / 3; }
  void generate(DeviceFrame& out, const RenderContext& ctx) override {
    out.channels.push_back(upload(*ctx.device, image_).channels[0]);
  }

private:
  Frame image_;
};

std::vector<Frame> run_sensor_chain(uint64_t seed) {
  Scene scene;
  scene.add_instance(scene.add_mesh(make_box({0.5f, 1.0f, 1.0f}), "box"), Eigen::Affine3f(Eigen::Translation3f(5, 0, 0)));
  World world;
  const BodyId body = world.add_kinematic(Pose{}, ConstantVelocity{});
  SensorManager manager(scene, world, test::devices(), {.seed = seed});
  auto cam = std::make_shared<GradientSensor>("cam", Mount{body, Pose{}}, SensorTiming{.rate = 10}, 64, 48);
  cam->add_filter(std::make_shared<BoxDownsample>(2));
  cam->add_filter(std::make_shared<GaussianNoise>(0.01));
  cam->add_filter(std::make_shared<PixelDependentNoise>(0.0325, 0.00627));
  cam->add_filter(std::make_shared<SrgbEncode>());
  cam->add_filter(std::make_shared<JpegArtifacts>(80));
  cam->add_filter(std::make_shared<ToRgba8>());
  manager.add_sensor(cam);
  for (int i = 0; i < 50; ++i) {
    world.step(0.01);
    manager.update();
  }
  manager.flush();
  std::vector<Frame> frames;
  while (auto f = cam->output().pop()) frames.push_back(*f);
  return frames;
}

}  // namespace

TEST_CASE("camera filters: the chain runs inside a sensor on the device worker, deterministically") {
  const std::vector<Frame> a = run_sensor_chain(9), b = run_sensor_chain(9), c = run_sensor_chain(10);
  REQUIRE(a.size() >= 4);
  REQUIRE(a.size() == b.size());
  REQUIRE(c.size() == a.size());
  for (size_t k = 0; k < a.size(); ++k) {
    const Channel* rgba = a[k].find("rgba8");
    REQUIRE(rgba);
    CHECK(rgba->width == 32);
    CHECK(rgba->height == 24);
    CHECK(a[k].find("color")->components == 3);
    CHECK(*rgba == *b[k].find("rgba8"));
    CHECK(!std::ranges::equal(a[k].find("color")->floats(), c[k].find("color")->floats()));
    if (k > 0) CHECK(!std::ranges::equal(a[k].find("color")->floats(), a[k - 1].find("color")->floats()));  // noise per frame
  }
}

TEST_CASE("camera filters: box downsample of a checkerboard gives exact block averages") {
  // 2x2 checker squares of one pixel, component k scaled by (k + 1) / 4;
  // plus a per-block offset so every output pixel differs.
  const Frame in = image(48, 24, 3, [](uint32_t x, uint32_t y, uint32_t c) {
    const float checker = float((x + y) % 2);
    const float block = float((x / 4) + 12 * (y / 4)) / 64.0f;
    return checker * float(c + 1) / 4.0f + block;
  });
  const Channel out = run(in, {std::make_shared<BoxDownsample>(4)});
  REQUIRE(out.width == 12);
  REQUIRE(out.height == 6);
  REQUIRE(out.components == 3);
  for (uint32_t y = 0; y < 6; ++y)
    for (uint32_t x = 0; x < 12; ++x)
      for (uint32_t c = 0; c < 3; ++c) {
        const float expected = 0.5f * float(c + 1) / 4.0f + float(x + 12 * y) / 64.0f;
        CHECK(out.at(x, y, c) == expected);  // 16 dyadic values: exact in float
      }
  // Factor 3 on a 1-component channel of another name (mean of 9 checker values).
  const Frame gray = image(9, 6, 1, [](uint32_t x, uint32_t y, uint32_t) { return float((x + y) % 2); }, "luma");
  const Channel g = run(gray, {std::make_shared<BoxDownsample>(3, "luma")}, context(), "luma");
  REQUIRE(g.width == 3);
  REQUIRE(g.height == 2);
  for (uint32_t y = 0; y < 2; ++y)
    for (uint32_t x = 0; x < 3; ++x) CHECK(g.at(x, y) == doctest::Approx((x + y) % 2 ? 5.0 / 9.0 : 4.0 / 9.0).epsilon(1e-6));
  // Factor 1 changes nothing.
  CHECK(std::ranges::equal(run(in, {std::make_shared<BoxDownsample>(1)}).floats(), in.channels[0].floats()));
}

TEST_CASE("camera filters: resize of a linear ramp stays linear") {
  const Frame in = image(64, 40, 2, [](uint32_t x, uint32_t y, uint32_t c) {
    return c == 0 ? 0.01f * float(x) + 0.02f * float(y) : 1.0f - 0.015f * float(y);
  });
  SUBCASE("down, every pixel") {
    const Channel out = run(in, {std::make_shared<Resize>(32, 20)});
    REQUIRE(out.width == 32);
    REQUIRE(out.height == 20);
    for (uint32_t y = 0; y < 20; ++y)
      for (uint32_t x = 0; x < 32; ++x) {
        const double sx = (x + 0.5) * 2 - 0.5, sy = (y + 0.5) * 2 - 0.5;
        CHECK(out.at(x, y, 0) == doctest::Approx(0.01 * sx + 0.02 * sy).epsilon(1e-5));
        CHECK(out.at(x, y, 1) == doctest::Approx(1.0 - 0.015 * sy).epsilon(1e-5));
      }
  }
  SUBCASE("up by 2.5 x 1.5, interior (edges clamp)") {
    const Channel out = run(in, {std::make_shared<Resize>(160, 60)});
    REQUIRE(out.width == 160);
    REQUIRE(out.height == 60);
    for (uint32_t y = 1; y < 59; ++y)
      for (uint32_t x = 2; x < 158; ++x) {
        const double sx = (x + 0.5) * 64.0 / 160.0 - 0.5, sy = (y + 0.5) * 40.0 / 60.0 - 0.5;
        CHECK(out.at(x, y, 0) == doctest::Approx(0.01 * sx + 0.02 * sy).epsilon(1e-5));
        CHECK(out.at(x, y, 1) == doctest::Approx(1.0 - 0.015 * sy).epsilon(1e-5));
      }
    // Second differences along a row vanish: linear, not just close.
    for (uint32_t x = 3; x < 157; ++x)
      CHECK(std::abs(out.at(x + 1, 30, 0) - 2 * out.at(x, 30, 0) + out.at(x - 1, 30, 0)) < 1e-6f);
  }
}

TEST_CASE("camera filters: additive white Gaussian noise has the asked sigma and zero mean") {
  const Frame in = image(400, 300, 3, [](uint32_t x, uint32_t, uint32_t) { return float(x) / 399.0f; });  // 3.6e5 values
  for (double sigma : {0.0093, 0.05}) {
    CAPTURE(sigma);
    const Channel out = run(in, {std::make_shared<GaussianNoise>(sigma)});
    const Stats s = noise_stats(out, in);
    CHECK(std::sqrt(s.var) == doctest::Approx(sigma).epsilon(0.03));
    CHECK(std::abs(s.mean) < 3 * sigma / std::sqrt(double(s.n)) + 1e-6);
  }
  // Zero noise changes nothing.
  CHECK(std::ranges::equal(run(in, {std::make_shared<GaussianNoise>(0.0)}).floats(), in.channels[0].floats()));
  CHECK(std::ranges::equal(run(in, {std::make_shared<PixelDependentNoise>(0.0, 0.0)}).floats(), in.channels[0].floats()));
}

// Every value against the documented draw, computed on the host: value i
// reads normal (i / 16) % 4 of Philox(stream, frame, element =
// (i / 64) * 16 + i % 16, draw_base). Sizes that are not multiples of 64 or
// of the kernel's packet exercise the tails.
TEST_CASE("camera filters: every noisy value is the documented Philox draw for its pixel and component") {
  const double s1 = 0.05, s2 = 0.01;
  for (uint32_t comps : {1u, 3u, 5u}) {
    for (uint32_t w : {1u, 17u, 37u, 64u}) {
      CAPTURE(comps);
      CAPTURE(w);
      const uint32_t h = 3;
      const Frame in = image(w, h, comps, [](uint32_t x, uint32_t y, uint32_t c) { return 0.1f * float((x + y + c) % 9); });
      const FilterContext ctx = context(0x1234567890ABCDEFull, 5);
      const Channel out = run(in, {std::make_shared<PixelDependentNoise>(s1, s2)}, ctx);
      const uint32_t draw_base = noise_draw_base(kPixelDependentNoiseKind, 0);
      const SclKey key = scl_philox_key(ctx.stream);
      size_t mismatches = 0;
      for (uint32_t i = 0; i < w * h * comps; ++i) {
        float z[4] = {};
        const uint32_t element = (i / 64) * 16 + i % 16;
        scl_gaussian4(scl_philox4x32_10(scl_philox_counter(ctx.frame, element, draw_base), key), z);
        const float v = in.channels[0].floats()[i];
        const double expected = v + std::sqrt(s2 * s2 + s1 * s1 * std::max(v, 0.0f)) * z[(i / 16) % 4];
        mismatches += std::abs(out.floats()[i] - expected) > 1e-5;
      }
      CHECK(mismatches == 0);
    }
  }
}

TEST_CASE("camera filters: pixel-dependent noise variance is L sigma1^2 + sigma2^2 (eq. 3.5)") {
  const double s1 = 0.0325, s2 = 0.00627;
  for (float level : {0.0f, 0.1f, 0.3f, 0.6f, 1.0f}) {
    CAPTURE(level);
    Frame in = image(256, 256, 3, [](uint32_t, uint32_t, uint32_t) { return 0.0f; });  // 1.97e5 values
    for (auto& v : in.channels[0].floats()) v = constant(level);
    const Channel out = run(in, {std::make_shared<PixelDependentNoise>(s1, s2)}, context(11, uint64_t(level * 10)));
    const Stats s = noise_stats(out, in);
    const double expected = level * s1 * s1 + s2 * s2;
    CHECK(s.var == doctest::Approx(expected).epsilon(0.03));
    CHECK(std::abs(s.mean) < 4 * std::sqrt(expected / s.n));
  }
}

TEST_CASE("camera filters: same seed gives the same bytes, another seed or frame other numbers") {
  const Frame in = image(128, 64, 3, [](uint32_t x, uint32_t y, uint32_t c) { return float(x + y + c) / 200.0f; });
  auto chain = [] {
    return std::vector<std::shared_ptr<DeviceFilter>>{std::make_shared<GaussianNoise>(0.01),
                                                      std::make_shared<PixelDependentNoise>(0.03, 0.005)};
  };
  const Channel a = run(in, chain(), context(5));
  const Channel b = run(in, chain(), context(5));
  REQUIRE(a.floats().size() == b.floats().size());
  CHECK(std::memcmp(a.floats().data(), b.floats().data(), a.floats().size() * sizeof(float)) == 0);
  const Channel c = run(in, chain(), context(6));
  const Channel d = run(in, chain(), context(5, 4));
  size_t same_c = 0, same_d = 0;
  for (size_t i = 0; i < a.floats().size(); ++i) same_c += a.floats()[i] == c.floats()[i], same_d += a.floats()[i] == d.floats()[i];
  CHECK(same_c < a.floats().size() / 100);
  CHECK(same_d < a.floats().size() / 100);

  // Two noise stages in one chain draw different numbers: two AWGN stages of
  // sigma s with distinct stage ids add up to sigma s sqrt(2), and the same
  // stage id would give 2 s (fully correlated).
  const Frame flat = image(400, 300, 3, [](uint32_t, uint32_t, uint32_t) { return 0.5f; });
  const double s = 0.02;
  const Channel two = run(flat, {std::make_shared<GaussianNoise>(s, "color", 0), std::make_shared<GaussianNoise>(s, "color", 1)});
  CHECK(std::sqrt(noise_stats(two, flat).var) == doctest::Approx(s * std::sqrt(2.0)).epsilon(0.03));
  const Channel same = run(flat, {std::make_shared<GaussianNoise>(s), std::make_shared<GaussianNoise>(s)});
  CHECK(std::sqrt(noise_stats(same, flat).var) == doctest::Approx(2 * s).epsilon(0.03));
  // AWGN and eq. 3.5 stages are independent by default: sigma^2 adds.
  const Channel mixed = run(flat, {std::make_shared<GaussianNoise>(s), std::make_shared<PixelDependentNoise>(0.0, s)});
  CHECK(std::sqrt(noise_stats(mixed, flat).var) == doctest::Approx(s * std::sqrt(2.0)).epsilon(0.03));
}

TEST_CASE("camera filters: gamma and sRGB encodings follow their formulas") {
  const Frame in = image(1024, 1, 3, [](uint32_t x, uint32_t, uint32_t c) {
    return (float(x) - 20.0f) / 980.0f + 0.001f * float(c);  // a little below 0 and above 1 too
  });
  const auto& v = in.channels[0].floats();
  const Channel g = run(in, {std::make_shared<Gamma>(2.2)});
  const Channel s = run(in, {std::make_shared<SrgbEncode>()});
  for (size_t i = 0; i < v.size(); ++i) {
    const double x = std::clamp(double(v[i]), 0.0, 1.0);
    CHECK(g.floats()[i] == doctest::Approx(std::pow(x, 1 / 2.2)).epsilon(1e-5).scale(1e-6));
    const double srgb = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055;
    CHECK(s.floats()[i] == doctest::Approx(srgb).epsilon(1e-5).scale(1e-6));
  }
  // The device's curve (kernels/image.cl: pow-free) against the exact one
  // on 2^20 values over [0, 1]: within a few float ulps, and its 8-bit
  // level is the exact curve's wherever the exact value is not within 1e-4
  // of a rounding boundary (k + 1/2) / 255; there it is at most one level off.
  const Frame dense = image(1024, 1024, 1, [](uint32_t x, uint32_t y, uint32_t) {
    return float(y * 1024 + x) / float(1024 * 1024 - 1);
  });
  const Channel ds = run(dense, {std::make_shared<SrgbEncode>()});
  const auto& dv = dense.channels[0].floats();
  double worst = 0;
  size_t off_by_one = 0;
  for (size_t i = 0; i < dv.size(); ++i) {
    const double x = dv[i], exact = x <= 0.0031308 ? 12.92 * x : 1.055 * std::pow(x, 1 / 2.4) - 0.055;
    worst = std::max(worst, std::abs(double(ds.floats()[i]) - exact));
    const long level = std::lround(255.0 * double(ds.floats()[i])), exact_level = std::lround(255.0 * exact);
    const double to_boundary = std::abs(std::abs(255.0 * exact - std::floor(255.0 * exact)) - 0.5);
    if (level != exact_level) {
      ++off_by_one;
      CHECK(std::abs(level - exact_level) == 1);
      CHECK(to_boundary < 1e-4);
    }
  }
  CHECK(worst < 5e-7);
  CHECK(off_by_one < 50);
  // RGBA: alpha stays linear.
  const Frame rgba = image(4, 1, 4, [](uint32_t x, uint32_t, uint32_t) { return 0.25f * float(x); });
  const Channel sa = run(rgba, {std::make_shared<SrgbEncode>()});
  for (uint32_t x = 0; x < 4; ++x) CHECK(sa.at(x, 0, 3) == 0.25f * float(x));
  CHECK(sa.at(2, 0, 0) == doctest::Approx(1.055 * std::pow(0.5, 1 / 2.4) - 0.055).epsilon(1e-5));
}

TEST_CASE("camera filters: a noise filter and the encoding after it fuse into one pass, with the two passes' bytes") {
  // The chain fuses as add_filter builds it.
  const auto chain = [](std::vector<std::shared_ptr<Filter>> filters) {
    Camera cam("c", Mount{}, SensorTiming{.rate = 10}, CameraParams{});
    for (auto& f : filters) cam.add_filter(f);
    std::vector<std::string> names;
    for (const auto& f : cam.device_filters()) names.push_back(f->name());
    return names;
  };
  using Names = std::vector<std::string>;
  CHECK(chain({std::make_shared<PixelDependentNoise>(0.03, 0.006), std::make_shared<SrgbEncode>(),
               std::make_shared<GaussianNoise>(0.01, "color", 1), std::make_shared<Gamma>(2.5)}) ==
        Names{"pixel-dependent noise sigma1=0.03 sigma2=0.006 + sRGB encode", "gaussian noise sigma=0.01 + gamma 2.5"});
  // Not fused: another channel, no noise, the encoding first, a filter that is no encoding.
  CHECK(chain({std::make_shared<GaussianNoise>(0.01), std::make_shared<SrgbEncode>("other")}).size() == 2);
  CHECK(chain({std::make_shared<GaussianNoise>(0.0), std::make_shared<SrgbEncode>()}).size() == 2);
  CHECK(chain({std::make_shared<SrgbEncode>(), std::make_shared<GaussianNoise>(0.01)}).size() == 2);
  CHECK(chain({std::make_shared<GaussianNoise>(0.01), std::make_shared<Grayscale>()}).size() == 2);

  // Bytes: 1, 3 and 4 components (alpha only clamped), a value count that
  // is no multiple of the packet (the kernel's scalar tail), values below 0
  // and above 1, each noise with each encoding.
  for (uint32_t comps : {1u, 3u, 4u}) {
    CAPTURE(comps);
    const Frame in = image(37, 11, comps, [](uint32_t x, uint32_t y, uint32_t c) {
      return -0.1f + 1.2f * float((x * 7 + y * 13 + c * 5) % 97) / 96.0f;
    });
    const std::shared_ptr<DeviceFilter> noises[] = {std::make_shared<GaussianNoise>(0.05),
                                                    std::make_shared<PixelDependentNoise>(0.0325, 0.00627)};
    const std::shared_ptr<DeviceFilter> encodings[] = {std::make_shared<SrgbEncode>(), std::make_shared<Gamma>(2.2)};
    for (const auto& noise : noises)
      for (const auto& encoding : encodings) {
        CAPTURE(noise->name());
        CAPTURE(encoding->name());
        const std::shared_ptr<DeviceFilter> fused = noise->fused_with(*encoding);
        REQUIRE(fused);
        const Channel one = run(in, {fused}), two = run(in, {noise, encoding});
        CHECK(std::memcmp(one.data(), two.data(), two.byte_size()) == 0);
        CHECK(!std::ranges::equal(one.floats(), run(in, {encoding}).floats()));  // the noise is there
      }
  }
}

TEST_CASE("camera filters: grayscale uses the Rec. 709 weights and gives one component") {
  const Frame in = image(16, 8, 3, [](uint32_t x, uint32_t y, uint32_t c) { return float((x * 7 + y * 3 + c * 5) % 11) / 10.0f; });
  const Channel out = run(in, {std::make_shared<Grayscale>()});
  REQUIRE(out.components == 1);
  REQUIRE(out.width == 16);
  REQUIRE(out.height == 8);
  const Channel& c = in.channels[0];
  for (uint32_t y = 0; y < 8; ++y)
    for (uint32_t x = 0; x < 16; ++x)
      CHECK(out.at(x, y) == doctest::Approx(0.2126 * c.at(x, y, 0) + 0.7152 * c.at(x, y, 1) + 0.0722 * c.at(x, y, 2)).epsilon(1e-6));
  // Pure primaries give the weights themselves.
  const Frame prim = image(3, 1, 3, [](uint32_t x, uint32_t, uint32_t k) { return x == k ? 1.0f : 0.0f; });
  const Channel w = run(prim, {std::make_shared<Grayscale>()});
  CHECK(w.floats()[0] == doctest::Approx(0.2126));
  CHECK(w.floats()[1] == doctest::Approx(0.7152));
  CHECK(w.floats()[2] == doctest::Approx(0.0722));
}

TEST_CASE("camera filters: a full Figure 2.3 chain on the device, then JPEG and RGBA8 on the host") {
  // Supersampled 2x, antialias, resize, noise, sRGB; 8-bit out.
  const Frame in = image(256, 128, 3, [](uint32_t x, uint32_t y, uint32_t c) {
    return 0.5f + 0.4f * std::sin(0.05f * float(x) + 0.3f * float(c)) * std::cos(0.07f * float(y));
  });
  DeviceFrame d = upload(test::device(), in);
  run_device_filters({std::make_shared<BoxDownsample>(2), std::make_shared<Resize>(100, 50),
                      std::make_shared<PixelDependentNoise>(0.0325, 0.00627), std::make_shared<SrgbEncode>()},
                     d, context());
  Frame f = download(test::device(), d);
  JpegArtifacts(90).apply(f, context());
  ToRgba8().apply(f, context());
  const Channel* rgba = f.find("rgba8");
  REQUIRE(rgba);
  CHECK(rgba->width == 100);
  CHECK(rgba->height == 50);
  CHECK(rgba->components == 4);
  CHECK(rgba->type() == ElementType::UInt8);  // 8-bit output is bytes, not floats 0..255
  const auto bytes = rgba8_bytes(*rgba);
  REQUIRE(bytes.size() == 100 * 50 * 4);
  CHECK(std::ranges::equal(bytes, rgba->values<uint8_t>()));
  const std::span<const float> color = f.channel("color").floats();
  size_t wrong = 0;
  for (size_t p = 0; p < 100 * 50; ++p) {
    for (size_t k = 0; k < 3; ++k)
      wrong += bytes[p * 4 + k] != std::lround(255.0f * std::clamp(color[p * 3 + k], 0.0f, 1.0f));
    wrong += bytes[p * 4 + 3] != 255;
  }
  CHECK(wrong == 0);
  CHECK_THROWS_AS(rgba8_bytes(f.channel("color")), Error);  // not uint8
  CHECK(f.find("color")->components == 3);  // the source channel is kept
}

TEST_CASE("camera filters: JPEG at lower quality has lower PSNR") {
  const Frame in = image(128, 96, 3, [](uint32_t x, uint32_t y, uint32_t c) {
    const float edge = ((x / 16 + y / 16) % 2) ? 0.8f : 0.2f;
    return std::clamp(edge + 0.1f * std::sin(0.3f * float(x * (c + 1))) + 0.002f * float(y), 0.0f, 1.0f);
  });
  // Quantize to 8 bits first so PSNR measures only the JPEG loss.
  Frame ref = in;
  for (auto& v : ref.channels[0].floats()) v = std::round(v * 255.0f) / 255.0f;
  double last = INFINITY;
  for (int q : {100, 90, 70, 40, 10}) {
    CAPTURE(q);
    Frame f = ref;
    JpegArtifacts(q).apply(f, context());
    for (float v : f.channels[0].floats()) CHECK((v >= 0.0f && v <= 1.0f && std::abs(std::round(v * 255) - v * 255) < 1e-3f));
    const double p = psnr(f.channels[0].floats(), ref.channels[0].floats());
    CHECK(p < last);
    CHECK(p > 15.0);
    last = p;
  }
  CHECK(last < 35.0);
  // Gray images too; the same input gives the same bytes.
  Frame g1 = image(64, 64, 1, [](uint32_t x, uint32_t y, uint32_t) { return float((x ^ y) & 63) / 63.0f; });
  Frame g2 = g1;
  JpegArtifacts(50).apply(g1, context());
  JpegArtifacts(50).apply(g2, context());
  CHECK(std::ranges::equal(g1.channels[0].floats(), g2.channels[0].floats()));
}

TEST_CASE("camera filters: bad input throws sensorcl::Error") {
  CHECK_THROWS_AS(GaussianNoise(-0.1), Error);
  CHECK_THROWS_AS(GaussianNoise(NAN), Error);
  CHECK_THROWS_AS(GaussianNoise(0.1, "color", 70000), Error);
  CHECK_THROWS_AS(PixelDependentNoise(-0.01, 0.01), Error);
  CHECK_THROWS_AS(PixelDependentNoise(0.01, -0.01), Error);
  CHECK_THROWS_AS(PixelDependentNoise(INFINITY, 0.01), Error);
  CHECK_THROWS_AS(BoxDownsample(0), Error);
  CHECK_THROWS_AS(Resize(0, 10), Error);
  CHECK_THROWS_AS(Resize(10, 0), Error);
  CHECK_THROWS_AS(Resize(1u << 20, 10), Error);
  CHECK_THROWS_AS(Gamma(0.0), Error);
  CHECK_THROWS_AS(Gamma(-2.2), Error);
  CHECK_THROWS_AS(JpegArtifacts(0), Error);
  CHECK_THROWS_AS(JpegArtifacts(101), Error);
  CHECK_THROWS_AS(JpegArtifacts(-5), Error);

  const Frame in = image(10, 6, 3, [](uint32_t, uint32_t, uint32_t) { return 0.5f; });
  DeviceFrame d = upload(test::device(), in);
  CHECK_THROWS_AS(BoxDownsample(4).enqueue(d, context()), Error);           // 10 x 6 not divisible by 4
  CHECK_THROWS_AS(GaussianNoise(0.1, "depth").enqueue(d, context()), Error);  // no such channel
  Frame f = in;
  CHECK_THROWS_AS(JpegArtifacts(50, "depth").apply(f, context()), Error);
  Frame two = image(4, 4, 2, [](uint32_t, uint32_t, uint32_t) { return 0.5f; });
  CHECK_THROWS_AS(JpegArtifacts(50).apply(two, context()), Error);
  CHECK_THROWS_AS(ToRgba8().apply(two, context()), Error);
  DeviceFrame d2 = upload(test::device(), two);
  CHECK_THROWS_AS(Grayscale().enqueue(d2, context()), Error);
  try {
    BoxDownsample(4).enqueue(d, context());
  } catch (const Error& e) {
    CHECK(std::string(e.what()).find("color") != std::string::npos);
    CHECK(std::string(e.what()).find("box downsample") != std::string::npos);
  }
}
