#pragma once
/* Atmosphere - the weather of a scene, which every sensor's model reads
 * (Scene::set_atmosphere; scenario key "scene": {"atmosphere": {...}}).
 *
 * | field           | unit | default         | meaning                                          |
 * |-----------------|------|-----------------|--------------------------------------------------|
 * | fog_visibility  | m    | 0 (no fog)      | meteorological optical range (MOR): 5 % contrast |
 * | fog_color       | -    | 0.8, 0.8, 0.8   | linear RGB of the camera's airlight               |
 * | rain_rate       | mm/h | 0               | rain: lidar extinction and drops, radar attenuation |
 * | snow_rate       | mm/h | 0               | snow (melted): lidar extinction and flakes        |
 *
 * What the sensors make of it:
 * - fog: extinction alpha = ln 20 / MOR and backscatter beta = 0.046 / MOR
 *   (Hahner et al., ICCV 2021, for 905 nm lidars; the camera uses the same
 *   alpha in Koschmieder's law: c e^(-alpha d) + fog_color (1 - e^(-alpha d)));
 * - rain: lidar extinction 0.01 R^0.6 per metre (R in mm/h, as MAVS), radar
 *   specific attenuation k R^a dB/km of ITU-R P.838-3 at its frequency
 *   (rain_attenuation_db_per_km());
 * - snow: lidar extinction pi n0 / lambda^3 (geometric optics, Q_ext = 2,
 *   over the flakes' size distribution below); radars ignore dry snow
 *   (its attenuation at 77 GHz is far below rain's);
 * - rain and snow: particles, each a chance of a false lidar return and of
 *   a drop-out behind it (sensors/lidar.hpp, lidar_precipitation_table()).
 * Particle sizes N(D) = n0 e^(-lambda D), per m^3 per mm of diameter D:
 *   rain (Marshall and Palmer 1948): n0 = 8000, lambda = 4.1 R^-0.21 / mm;
 *   snow (Gunn and Marshall 1958, melted diameters): n0 = 3800 R^-0.87,
 *   lambda = 2.55 R^-0.48 / mm, scaled to flake diameters by
 *   (rho_water / rho_snow)^(1/3) = 10^(1/3) for snow of density 0.1.
 * Reflectivity of a particle that filled a beam (the lidar's intensity
 * unit): rain 0.05 (a water sphere's backscatter, Fresnel and glory), snow
 * 0.8 (fresh snow's albedo near 900 nm). Rain and snow at once (sleet) is
 * refused: mixed populations are not modelled.
 * Set it before a manager's first update(): devices read it per frame.
 */
#include <Eigen/Core>

#include "sensorcl/engine/base/export.hpp"

namespace sensorcl {

struct SENSORCL_API Atmosphere {
  double fog_visibility = 0.0;  // m; 0: no fog
  Eigen::Vector3f fog_color{0.8f, 0.8f, 0.8f};
  double rain_rate = 0.0;  // mm/h
  double snow_rate = 0.0;  // mm/h of melted water

  // The precipitation's particles: N(D) = n0 e^(-lambda D) per m^3 per mm.
  struct Particles {
    double n0 = 0;            // 1/(m^3 mm); 0: none
    double lambda = 0;        // 1/mm
    double reflectivity = 0;  // of a beam-filling particle
  };
  Particles particles() const;

  bool has_fog() const { return fog_visibility > 0; }
  double fog_extinction() const;   // alpha, 1/m (0 without fog)
  double fog_backscatter() const;  // beta, 1/(m sr) (0 without fog)
  double snow_extinction() const;  // 1/m
  double lidar_extinction() const; // fog, rain and snow, 1/m
  // Throws sensorcl::Error for a negative or non-finite value.
  void validate() const;
};

// ITU-R P.838-3 specific attenuation of rain, horizontal polarisation, in
// dB/km at `frequency_hz` (1 to 1000 GHz) for `rain_rate` mm/h.
SENSORCL_API double rain_attenuation_db_per_km(double frequency_hz, double rain_rate);

}  // namespace sensorcl
