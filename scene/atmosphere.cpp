// Fog and rain coefficients (scene/atmosphere.hpp states the laws).
#include "sensorcl/scene/atmosphere.hpp"

#include <cmath>

#include "sensorcl/engine/base/error.hpp"

namespace sensorcl {

double Atmosphere::fog_extinction() const { return has_fog() ? std::log(20.0) / fog_visibility : 0.0; }
double Atmosphere::fog_backscatter() const { return has_fog() ? 0.046 / fog_visibility : 0.0; }
double Atmosphere::lidar_extinction() const {
  return fog_extinction() + (rain_rate > 0 ? 0.01 * std::pow(rain_rate, 0.6) : 0.0) + snow_extinction();
}

Atmosphere::Particles Atmosphere::particles() const {
  if (rain_rate > 0) return {8000.0, 4.1 * std::pow(rain_rate, -0.21), 0.05};
  if (snow_rate > 0) {
    const double flake = std::cbrt(10.0);  // flake / melted diameter at density 0.1
    return {3800.0 * std::pow(snow_rate, -0.87) / flake, 2.55 * std::pow(snow_rate, -0.48) / flake, 0.8};
  }
  return {};
}

// Twice the geometric cross-section per volume: integral of 2 n0 e^(-lambda D)
// pi D^2 / 4 over D = pi n0 / lambda^3, in mm^2 / m^3.
double Atmosphere::snow_extinction() const {
  if (!(snow_rate > 0)) return 0.0;
  const Particles p = particles();
  return M_PI * p.n0 / std::pow(p.lambda, 3) * 1e-6;
}

void Atmosphere::validate() const {
  const auto check = [](double v, const char* what) {
    if (!(v >= 0) || !std::isfinite(v)) throw Error(std::string(what) + " must be finite and >= 0", "atmosphere");
  };
  check(fog_visibility, "fog visibility");
  check(rain_rate, "rain rate");
  check(snow_rate, "snow rate");
  if (rain_rate > 0 && snow_rate > 0)
    throw Error("rain and snow at once (sleet) are not modelled: set one of them", "atmosphere");
  for (int c = 0; c < 3; ++c) check(fog_color[c], "fog colour");
}

// The recommendation's curve fits (Tables 1 and 3): log10 k and alpha as
// sums of Gaussians in log10 f (GHz) plus a line.
double rain_attenuation_db_per_km(double frequency_hz, double rain_rate) {
  if (!(rain_rate > 0)) return 0.0;
  const double x = std::log10(frequency_hz * 1e-9);
  const auto gaussians = [x](const double (*terms)[3], int n) {
    double s = 0;
    for (int j = 0; j < n; ++j) s += terms[j][0] * std::exp(-std::pow((x - terms[j][1]) / terms[j][2], 2));
    return s;
  };
  static const double k_h[4][3] = {{-5.33980, -0.10008, 1.13098}, {-0.35351, 1.26970, 0.45400},
                                   {-0.23789, 0.86036, 0.15354}, {-0.94158, 0.64552, 0.16817}};
  static const double alpha_h[5][3] = {{-0.14318, 1.82442, -0.55187}, {0.29591, 0.77564, 0.19822},
                                       {0.32177, 0.63773, 0.13164}, {-5.37610, -0.96230, 1.47828},
                                       {16.1721, -3.29980, 3.43990}};
  const double k = std::pow(10.0, gaussians(k_h, 4) - 0.18961 * x + 0.71147);
  const double alpha = gaussians(alpha_h, 5) + 0.67849 * x - 1.95537;
  return k * std::pow(rain_rate, alpha);
}

}  // namespace sensorcl
