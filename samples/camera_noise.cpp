// camera_noise: the report's Figure 3.4 check. The two camera noise models of
// report §3.2, run through SensorCL's device filters on the default device,
// applied to a synthetic linear RGB image (R ramps 0..1 left to right, G top
// to bottom, B along the diagonal):
//   * additive white Gaussian noise, sigma = 0.0093          (GaussianNoise)
//   * pixel-dependent noise of eq. 3.5,
//       sigma^2 = 0.0325^2 I + 0.00627^2                      (PixelDependentNoise)
// It then estimates both back from the noisy frames as the report did from
// SIDD: bin the values by their true intensity, take each bin's noise
// variance, and fit variance = sigma1^2 I + sigma2^2 by weighted least
// squares (weights n / var^2, the inverse variance of a sample variance).
//
// Prints, on one line each,
//   sigma1=<value> sigma2=<value>     the fit of the pixel-dependent model
//   awgn_sigma=<value>                the standard deviation of the AWGN model
// and writes to DIR:
//   clean.png, awgn.png, pixel_dependent.png   frame 0, sRGB-encoded (SrgbEncode, ToRgba8)
//   fit.csv   intensity,count,variance_pixel_dependent,variance_awgn,fit_variance,model_variance
//   fit.gp / fit.png   variance against intensity with the fitted line (gnuplot;
//             without gnuplot the CSV is still written, a message says so, exit 0)
// Exit 1 on a runtime error, 2 on a usage error.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/device_frame.hpp"
#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/image_io.hpp"
#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/engine/base/plot.hpp"
#include "sensorcl/sensors/camera_filters.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

constexpr double kAwgnSigma = 0.0093;
constexpr double kSigma1 = 0.0325, kSigma2 = 0.00627;

struct Bin {
  double n = 0, sum_i = 0, sum_pd = 0, sum2_pd = 0, sum_aw = 0, sum2_aw = 0;
  double intensity() const { return sum_i / n; }
  static double variance(double n, double s, double s2) { return s2 / n - (s / n) * (s / n); }
};

Frame synthetic(uint32_t w, uint32_t h) {
  Frame f;
  Channel c("color", ElementType::Float32, w, h, 3, "1");
  for (uint32_t y = 0; y < h; ++y)
    for (uint32_t x = 0; x < w; ++x) {
      float* p = c.floats().data() + (size_t(y) * w + x) * 3;
      const float u = float(x) / float(w - 1), v = float(y) / float(h - 1);
      p[0] = u;
      p[1] = v;
      p[2] = 0.5f * (u + v);
    }
  f.channels.push_back(std::move(c));
  return f;
}

// Runs `filters` on a fresh upload of `clean`, returns the noisy linear
// image; with `png` also writes it sRGB-encoded.
std::vector<float> apply(Device& dev, const Frame& clean, std::vector<std::shared_ptr<DeviceFilter>> filters,
                         const FilterContext& ctx, const fs::path& png) {
  DeviceFrame d = upload(dev, clean);
  run_device_filters(filters, d, ctx);
  const Frame noisy = download(dev, d);
  std::vector<float> linear(noisy.channels[0].floats().begin(), noisy.channels[0].floats().end());
  if (!png.empty()) {
    run_device_filters({std::make_shared<SrgbEncode>()}, d, ctx);
    Frame encoded = download(dev, d);
    ToRgba8().apply(encoded, ctx);
    const Channel& rgba = *encoded.find("rgba8");
    write_png(png, rgba);
  }
  return linear;
}

std::string plot_script(double s1, double s2) {
  char fit[256];
  std::snprintf(fit, sizeof fit, "fit: sigma1 = %.5f, sigma2 = %.5f", s1, s2);
  return std::string(
             "# Report Figure 3.4: noise variance against intensity, with the fitted line.\n"
             "if (strstrt(GPVAL_TERMINALS, 'pngcairo') > 0) {\n"
             "  set terminal pngcairo noenhanced size 900,600\n"
             "} else {\n"
             "  set terminal png noenhanced size 900,600\n"
             "}\n"
             "set output 'fit.png'\n"
             "set datafile separator ','\n"
             "set title 'Noise variance vs intensity (linear RGB), cf. report Figure 3.4'\n"
             "set grid\nset key top left\nset xlabel 'true intensity I'\nset ylabel 'variance'\n"
             "set xrange [0:1]\n"
             "plot 'fit.csv' using 1:3 with points pt 7 ps 0.8 title 'pixel-dependent (measured)', \\\n"
             "     'fit.csv' using 1:5 with lines lw 2 title '") +
         fit +
         "', \\\n"
         "     'fit.csv' using 1:6 with lines dt 2 title 'model 0.0325^2 I + 0.00627^2', \\\n"
         "     'fit.csv' using 1:4 with points pt 6 ps 0.8 title 'AWGN sigma 0.0093 (measured)'\n";
}

}  // namespace

int main(int argc, char** argv) {
  cli::CommandLine cmd("camera_noise",
                       "Report Figure 3.4: AWGN (sigma 0.0093) and eq. 3.5 noise (sigma^2 = 0.0325^2 I + 0.00627^2) "
                       "through the device filters on a synthetic image; bins by intensity, fits variance = "
                       "sigma1^2 I + sigma2^2, prints 'sigma1=.. sigma2=..', writes noisy PNGs, fit.csv and fit.png.");
  std::string out_arg = "out/camera_noise";
  uint64_t seed = 1;
  uint32_t width = 1024, height = 512, frames = 4, bins = 32;
  cmd.option("--out", "DIR", "output directory, created if missing (default out/camera_noise)", &out_arg);
  cmd.option("--seed", "N", "noise seed (default 1)", &seed, cli::kAnySeed);
  const cli::Range<uint32_t> side{2, 16384};
  cmd.option("--width", "W", "image width (default 1024)", &width, side);
  cmd.option("--height", "H", "image height (default 512)", &height, side);
  cmd.option("--frames", "N", "frames, each with its own noise (default 4)", &frames, cli::Range<uint32_t>{1, 1000});
  cmd.option("--bins", "N", "intensity bins (default 32)", &bins, cli::Range<uint32_t>{2, 1000});
  cmd.parse(argc, argv);
  if (out_arg.empty()) cmd.fail("--out needs a directory");

  return cmd.run([&] {
    const fs::path out = cli::output_directory(out_arg);

    DeviceSet devices = DeviceSet::open();
    Device& dev = devices[0];
    const Frame clean = synthetic(width, height);
    const std::span<const float> truth = clean.channels[0].floats();
    {
      Frame view = clean;
      DeviceFrame d = upload(dev, view);
      FilterContext ctx{&dev, 0, 0, seed, 0, 0};
      run_device_filters({std::make_shared<SrgbEncode>()}, d, ctx);
      Frame enc = download(dev, d);
      ToRgba8().apply(enc, ctx);
      write_png(out / "clean.png", rgba8_bytes(*enc.find("rgba8")), width, height, 4);
    }

    auto awgn = std::make_shared<GaussianNoise>(kAwgnSigma);
    auto pixel = std::make_shared<PixelDependentNoise>(kSigma1, kSigma2);
    std::vector<Bin> hist(bins);
    double aw_n = 0, aw_sum = 0, aw_sum2 = 0;
    for (uint32_t k = 0; k < frames; ++k) {
      FilterContext ctx{&dev, 0, k, seed, 0, 0};
      const std::vector<float> a = apply(dev, clean, {awgn}, ctx, k == 0 ? out / "awgn.png" : fs::path());
      const std::vector<float> p = apply(dev, clean, {pixel}, ctx, k == 0 ? out / "pixel_dependent.png" : fs::path());
      for (size_t i = 0; i < truth.size(); ++i) {
        const double l = truth[i];
        Bin& b = hist[std::min<size_t>(size_t(l * bins), bins - 1)];
        const double ep = double(p[i]) - l, ea = double(a[i]) - l;
        b.n += 1;
        b.sum_i += l;
        b.sum_pd += ep;
        b.sum2_pd += ep * ep;
        b.sum_aw += ea;
        b.sum2_aw += ea * ea;
        aw_n += 1;
        aw_sum += ea;
        aw_sum2 += ea * ea;
      }
    }

    // Weighted least squares: var_i = a I_i + b, weights n_i / var_i^2.
    double sw = 0, sx = 0, sy = 0, sxx = 0, sxy = 0;
    for (const Bin& b : hist) {
      if (b.n < 2) continue;
      const double v = Bin::variance(b.n, b.sum_pd, b.sum2_pd), x = b.intensity();
      const double w = b.n / (v * v);
      sw += w, sx += w * x, sy += w * v, sxx += w * x * x, sxy += w * x * v;
    }
    const double det = sw * sxx - sx * sx;
    if (!(det > 0)) throw Error("degenerate fit (too few filled bins)", "camera_noise");
    const double slope = (sw * sxy - sx * sy) / det, intercept = (sxx * sy - sx * sxy) / det;
    const double sigma1 = std::sqrt(std::max(slope, 0.0)), sigma2 = std::sqrt(std::max(intercept, 0.0));
    const double awgn_sigma = std::sqrt(Bin::variance(aw_n, aw_sum, aw_sum2));

    std::string csv = "intensity,count,variance_pixel_dependent,variance_awgn,fit_variance,model_variance\n";
    for (const Bin& b : hist) {
      if (b.n < 2) continue;
      const double x = b.intensity();
      char line[256];
      std::snprintf(line, sizeof line, "%.6f,%.0f,%.9g,%.9g,%.9g,%.9g\n", x, b.n, Bin::variance(b.n, b.sum_pd, b.sum2_pd),
                    Bin::variance(b.n, b.sum_aw, b.sum2_aw), slope * x + intercept, kSigma1 * kSigma1 * x + kSigma2 * kSigma2);
      csv += line;
    }
    plot::write_file(out / "fit.csv", csv);
    plot::write_file(out / "fit.gp", plot_script(sigma1, sigma2));

    std::printf("camera_noise: %u frames of %ux%u RGB on %s, %.3g noisy values per model, %u bins\n", frames, width,
                height, dev.label().c_str(), aw_n, bins);
    std::printf("sigma1=%.6g sigma2=%.6g\n", sigma1, sigma2);
    std::printf("awgn_sigma=%.6g\n", awgn_sigma);
    std::printf("  (set: sigma1=%g sigma2=%g, awgn sigma=%g)\n", kSigma1, kSigma2, kAwgnSigma);
    if (!plot::have_gnuplot()) {
      std::printf("gnuplot not found: fit.png not drawn (install gnuplot-nox, scripts/deps.sh; "
                  "then run `gnuplot fit.gp` in %s)\n",
                  out.string().c_str());
    } else {
      if (!plot::run_gnuplot(out, "fit.gp")) throw Error("gnuplot failed on fit.gp", out.string());
    }
    std::printf("outputs in %s (clean.png, awgn.png, pixel_dependent.png, fit.csv, fit.gp%s)\n", out.string().c_str(),
                plot::have_gnuplot() ? ", fit.png" : "");
    return 0;
  });
}
