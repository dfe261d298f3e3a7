// imu_stationary: the report's Figure 6.1 set-up. A stationary IMU (resting
// level on a table) records at 100 Hz with the report's noise parameters:
//   accelerometer r_a = 0.0075 m/s^2, b_0 = 0.001 m/s^2, t_a = 0.1 s
//   gyroscope     r_a = 0.001 rad/s, no drift (b_0 = 0, t_a = 0)
// (ImuParams: noise_stddev = r_a, random_walk_stddev = b_0,
// random_walk_time = t_a; see sensors/noise_models.hpp). The world steps at
// 100 Hz; update() once at t = 0 and after every step.
//
//   imu_stationary [--out DIR] [--seed N] [--seconds S]
//
// Outputs:
//   DIR/imu.csv         t,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z  (sensor frame, SI units)
//   DIR/allan.csv       tau_s, overlapping Allan deviation of each channel, and the
//                       model sqrt(r_a^2 tau0 / tau + b_0^2 tau / (3 t_a)) of the accelerometer
//   DIR/timeseries.png  accel_z and gyro_z against time
//   DIR/allan.png       Allan deviation of accel_z and gyro_z (log-log) with the model lines
//   DIR/*.gp            the gnuplot scripts that drew them
// The PNGs need the `gnuplot` binary (scripts/deps.sh installs gnuplot-nox);
// without it the CSVs are still written, a message says so, and the exit
// status is 0. Exit 1 on a runtime error, 2 on a usage error.
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/sensor_manager.hpp"
#include "sensorcl/engine/base/cli.hpp"
#include "sensorcl/engine/base/plot.hpp"
#include "sensorcl/scene/scene.hpp"
#include "sensorcl/sensors/imu.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

constexpr double kRate = 100.0;  // Hz, IMU and world
constexpr double kAccelSigma = 0.0075, kAccelB0 = 0.001, kAccelTa = 0.1, kGyroSigma = 0.001;

using plot::have_gnuplot;
using plot::run_gnuplot;
using plot::write_file;

}  // namespace

int main(int argc, char** argv) {
  std::string out_arg = "out/imu_stationary";
  uint64_t seed = 1;
  double seconds = 180.0;
  cli::CommandLine cmd("imu_stationary",
                       "The report's Figure 6.1: a stationary, level IMU at 100 Hz with accelerometer noise\n"
                       "r_a 0.0075 m/s^2, bias drift b_0 0.001 m/s^2, t_a 0.1 s and gyroscope noise 0.001 rad/s\n"
                       "(no drift). Writes DIR/imu.csv (t,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z; sensor\n"
                       "frame, SI units), DIR/allan.csv (overlapping Allan deviations), and with gnuplot\n"
                       "DIR/timeseries.png (accel_z, gyro_z) and DIR/allan.png (log-log, with the model).");
  cmd.option("--out", "DIR", "output directory, created if missing (default out/imu_stationary)", &out_arg);
  cmd.option("--seed", "N", "noise seed (default 1)", &seed, cli::kAnySeed);
  cmd.option("--seconds", "S", "simulated seconds, rounded to 0.01 s steps (default 180)", &seconds,
             cli::Range{0.04, 86400.0});
  cmd.parse(argc, argv);

  return cmd.run([&] {
    const fs::path out = cli::output_directory(out_arg);

    World world;
    const BodyId table = world.add_kinematic(Pose{}, ConstantVelocity{});
    Scene scene;  // nothing to see: the IMU is a lockstep sensor
    DeviceSet devices = DeviceSet::open();
    SensorManager manager(scene, world, devices, {.seed = seed});
    ImuParams p;
    p.accel.noise.noise_stddev = Eigen::Vector3d::Constant(kAccelSigma);
    p.accel.noise.random_walk_stddev = Eigen::Vector3d::Constant(kAccelB0);
    p.accel.noise.random_walk_time = kAccelTa;
    p.gyro.noise.noise_stddev = Eigen::Vector3d::Constant(kGyroSigma);
    auto imu = std::make_shared<Imu>("imu", Mount{table, Pose{}}, SensorTiming{.rate = kRate}, p);
    manager.add_sensor(imu);

    std::vector<double> columns[6];
    const fs::path csv_path = out / "imu.csv";
    cli::OutputFile csv(csv_path);
    csv << "t,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z\n";
    imu->output().set_history(1);
    imu->output().on_frame([&](const Frame& f) {
      char line[256];
      const std::span<const float> a = f.channel("accel").floats();
      const std::span<const float> g = f.channel("gyro").floats();
      std::snprintf(line, sizeof line, "%.2f,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g\n", f.start, a[0], a[1], a[2], g[0], g[1],
                    g[2]);
      csv << line;
      for (int i = 0; i < 3; ++i) {
        columns[i].push_back(a[i]);
        columns[3 + i].push_back(g[i]);
      }
    });
    manager.update();  // t = 0
    const auto steps = std::llround(seconds * kRate);
    for (long long i = 0; i < steps; ++i) {
      world.step(1.0 / kRate);
      manager.update();
    }
    manager.flush();
    csv.close();

    const size_t n = columns[0].size();
    const double tau0 = 1.0 / kRate;
    const std::vector<size_t> m = allan_cluster_sizes(n, 4);
    std::vector<std::vector<double>> adev;
    for (const auto& c : columns) adev.push_back(allan_deviation(c, m));
    {
      std::string text = "tau_s,accel_x,accel_y,accel_z,gyro_x,gyro_y,gyro_z,accel_model\n";
      char line[320];
      for (size_t i = 0; i < m.size(); ++i) {
        const double tau = m[i] * tau0;
        const double model = std::sqrt(kAccelSigma * kAccelSigma * tau0 / tau + kAccelB0 * kAccelB0 * tau / (3 * kAccelTa));
        std::snprintf(line, sizeof line, "%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n", tau, adev[0][i], adev[1][i],
                      adev[2][i], adev[3][i], adev[4][i], adev[5][i], model);
        text += line;
      }
      write_file(out / "allan.csv", text);
    }

    // Mean and sigma of accel_z and gyro_z, for the summary.
    auto mean_sd = [](const std::vector<double>& v) {
      double s = 0, ss = 0;
      for (double x : v) s += x;
      const double mean = s / double(v.size());
      for (double x : v) ss += (x - mean) * (x - mean);
      return std::pair{mean, std::sqrt(ss / double(v.size() > 1 ? v.size() - 1 : 1))};
    };
    const auto [az_mean, az_sd] = mean_sd(columns[2]);
    const auto [gz_mean, gz_sd] = mean_sd(columns[5]);
    std::printf("imu_stationary: %zu samples at %g Hz (%.2f s), seed %llu\n", n, kRate, world.time(),
                static_cast<unsigned long long>(seed));
    std::printf("  accel_z mean %.5f m/s^2, sigma %.5f (white r_a %.4f plus drift)\n", az_mean, az_sd, kAccelSigma);
    std::printf("  gyro_z  mean %.6f rad/s, sigma %.6f (r_a %.4f)\n", gz_mean, gz_sd, kGyroSigma);
    if (!m.empty())
      std::printf("  Allan deviation of accel_z: %.3g at tau %.2f s, %.3g at tau %.2f s\n", adev[2].front(),
                  m.front() * tau0, adev[2].back(), m.back() * tau0);

    write_file(out / "timeseries.gp",
               "set terminal pngcairo noenhanced size 1000,700\n"
               "set output 'timeseries.png'\n"
               "set datafile separator ','\n"
               "set multiplot layout 2,1 title 'Stationary IMU, 100 Hz (report Figure 6.1 parameters)'\n"
               "set xlabel 't (s)'\nset ylabel 'accel z (m/s^2)'\nset grid\n"
               "plot 'imu.csv' using 1:4 with lines lw 1 title 'accel_z'\n"
               "set ylabel 'gyro z (rad/s)'\n"
               "plot 'imu.csv' using 1:7 with lines lw 1 lc 2 title 'gyro_z'\n"
               "unset multiplot\n");
    write_file(out / "allan.gp",
               "set terminal pngcairo noenhanced size 900,650\n"
               "set output 'allan.png'\n"
               "set datafile separator ','\n"
               "set logscale xy\nset grid\nset key bottom left\n"
               "set title 'Overlapping Allan deviation, stationary IMU'\n"
               "set xlabel 'tau (s)'\nset ylabel 'Allan deviation (m/s^2, rad/s)'\n"
               "plot 'allan.csv' using 1:4 skip 1 with linespoints pt 7 ps 0.6 title 'accel_z', "
               "'allan.csv' using 1:8 skip 1 with lines dt 2 lw 2 title 'accel model: white + random walk', "
               "'allan.csv' using 1:7 skip 1 with linespoints pt 7 ps 0.6 title 'gyro_z', "
               "'allan.csv' using 1:(" + std::to_string(kGyroSigma) + "*sqrt(" + std::to_string(tau0) +
                   "/$1)) skip 1 with lines dt 2 lw 2 title 'gyro model: white'\n");
    if (!have_gnuplot()) {
      std::printf("gnuplot not found: timeseries.png and allan.png not drawn (install gnuplot-nox, "
                  "scripts/deps.sh; then run `gnuplot timeseries.gp allan.gp` in %s)\n",
                  out.string().c_str());
    } else {
      if (!run_gnuplot(out, "timeseries.gp") || !run_gnuplot(out, "allan.gp"))
        throw Error("gnuplot failed on timeseries.gp or allan.gp", out.string());
      std::printf("  plots: timeseries.png, allan.png\n");
    }
    std::printf("outputs in %s (imu.csv, allan.csv, timeseries.gp, allan.gp)\n", out.string().c_str());
    return 0;
  });
}
