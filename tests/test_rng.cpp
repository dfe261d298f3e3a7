// Philox4x32-10 (kernels/philox.h): known answers on host and devices, host
// and device streams bit-identical, distinct streams for distinct inputs,
// and the statistics of the unit floats and Box-Muller normals.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstdint>
#include <set>
#include <string>
#include <vector>

#include "sensorcl/engine/device_set.hpp"
#include "sensorcl/engine/noise_stream.hpp"
#include "sensorcl/kernels/philox.h"
#include "tests/support.hpp"

using namespace sensorcl;

namespace {

struct Kat {
  SclU32x4 counter;
  SclKey key;
  SclU32x4 expected;
};

// Random123 tests/kat_vectors, the three "philox4x32 10" lines
// (name, rounds, CTR[4], KEY[2], EXPECTED[4]).
constexpr Kat kKats[] = {
    {{{0x00000000u, 0x00000000u, 0x00000000u, 0x00000000u}},
     {{0x00000000u, 0x00000000u}},
     {{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u}}},
    {{{0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu}},
     {{0xffffffffu, 0xffffffffu}},
     {{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu}}},
    {{{0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}},
     {{0xa4093822u, 0x299f31d0u}},
     {{0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u}}},
};

constexpr bool same(const SclU32x4& a, const SclU32x4& b) {
  return a.v[0] == b.v[0] && a.v[1] == b.v[1] && a.v[2] == b.v[2] && a.v[3] == b.v[3];
}

// The integer part is constexpr on the host: the known answers hold at compile time.
static_assert(same(scl_philox4x32_10(kKats[0].counter, kKats[0].key), kKats[0].expected));
static_assert(same(scl_philox4x32_10(kKats[1].counter, kKats[1].key), kKats[1].expected));
static_assert(same(scl_philox4x32_10(kKats[2].counter, kKats[2].key), kKats[2].expected));
static_assert(scl_u32_to_unit_float(0u) == 0x1.0p-24f && scl_u32_to_unit_float(~0u) == 1.0f);

std::array<uint32_t, 4> words(const SclU32x4& r) { return {r.v[0], r.v[1], r.v[2], r.v[3]}; }

struct Probe {
  std::vector<uint32_t> u32;  // 4 per element
  std::vector<float> normal;  // 2 per element
};

Probe device_probe(Device& dev, uint64_t stream, uint64_t frame, uint32_t count) {
  cl::Kernel k = dev.kernel("rng_probe.cl", "rng_probe");
  cl::Buffer u32(dev.context(), CL_MEM_WRITE_ONLY, size_t(count) * 4 * sizeof(uint32_t));
  cl::Buffer normal(dev.context(), CL_MEM_WRITE_ONLY, size_t(count) * 2 * sizeof(float));
  k.setArg(0, cl_ulong(stream));
  k.setArg(1, cl_ulong(frame));
  k.setArg(2, cl_uint(count));
  k.setArg(3, u32);
  k.setArg(4, normal);
  dev.launch("rng probe", k, cl::NDRange(count));
  Probe p;
  p.u32.resize(size_t(count) * 4);
  p.normal.resize(size_t(count) * 2);
  dev.queue().enqueueReadBuffer(u32, CL_TRUE, 0, p.u32.size() * sizeof(uint32_t), p.u32.data());
  dev.queue().enqueueReadBuffer(normal, CL_TRUE, 0, p.normal.size() * sizeof(float),
                                p.normal.data());
  return p;
}

Probe host_probe(uint64_t stream, uint64_t frame, uint32_t count) {
  Probe p;
  p.u32.reserve(size_t(count) * 4);
  p.normal.reserve(size_t(count) * 2);
  for (uint32_t i = 0; i < count; ++i) {
    const SclU32x4 r = scl_random_u32x4(stream, frame, i, 0u);
    for (uint32_t w : r.v) p.u32.push_back(w);
    float z0 = 0.0f, z1 = 0.0f;
    scl_gaussian2(r, &z0, &z1);
    p.normal.push_back(z0);
    p.normal.push_back(z1);
  }
  return p;
}

// Sample moments of xs: mean, variance, skewness, kurtosis (not excess).
struct Moments {
  double mean, variance, skewness, kurtosis;
};
Moments moments(const std::vector<float>& xs) {
  double s = 0.0;
  for (float x : xs) s += x;
  const double n = double(xs.size()), mean = s / n;
  double m2 = 0.0, m3 = 0.0, m4 = 0.0;
  for (float x : xs) {
    const double d = x - mean, d2 = d * d;
    m2 += d2;
    m3 += d2 * d;
    m4 += d2 * d2;
  }
  m2 /= n;
  m3 /= n;
  m4 /= n;
  return {mean, m2, m3 / std::pow(m2, 1.5), m4 / (m2 * m2)};
}

void check_standard_normal(const std::vector<float>& z) {
  const double n = double(z.size());
  const Moments m = moments(z);
  INFO("mean " << m.mean << " variance " << m.variance << " skewness " << m.skewness
               << " kurtosis " << m.kurtosis << " over " << z.size());
  // 4 standard errors of each sample moment of a normal.
  CHECK(std::abs(m.mean) < 4.0 * std::sqrt(1.0 / n));
  CHECK(std::abs(m.variance - 1.0) < 4.0 * std::sqrt(2.0 / n));
  CHECK(std::abs(m.skewness) < 4.0 * std::sqrt(6.0 / n));
  CHECK(std::abs(m.kurtosis - 3.0) < 4.0 * std::sqrt(24.0 / n));
  // Box-Muller with u in [2^-24, 1]: |z| <= sqrt(-2 ln 2^-24) = 5.77.
  const auto [lo, hi] = std::minmax_element(z.begin(), z.end());
  CHECK(*lo >= -5.8f);
  CHECK(*hi <= 5.8f);
  CHECK(std::all_of(z.begin(), z.end(), [](float x) { return std::isfinite(x); }));
  // The pair (z0, z1) of one draw is uncorrelated.
  double c = 0.0;
  for (size_t i = 0; i + 1 < z.size(); i += 2) c += double(z[i]) * z[i + 1];
  CHECK(std::abs(c / (n / 2)) < 4.0 * std::sqrt(2.0 / n));
}

constexpr uint64_t kSeed = 0x0123456789ABCDEFull;

}  // namespace

TEST_CASE("rng: Philox4x32-10 matches the Random123 known answers on the host") {
  for (const Kat& kat : kKats) {
    const SclU32x4 r = scl_philox4x32_10(kat.counter, kat.key);
    CHECK(words(r) == words(kat.expected));
  }
  // The project convention is a thin layer over the raw generator.
  const uint64_t stream = 0xA4093822299F31D0ull ^ 0xFFFFFFFFull;  // any stream
  const SclKey key = scl_philox_key(stream);
  CHECK(key.v[0] == uint32_t(stream));
  CHECK(key.v[1] == uint32_t(stream >> 32));
  const SclU32x4 ctr = scl_philox_counter(0x0000000500000003ull, 11u, 2u);
  CHECK(words(ctr) == std::array<uint32_t, 4>{3u, 5u, 11u, 2u});
  CHECK(words(scl_random_u32x4(stream, 0x0000000500000003ull, 11u, 2u)) ==
        words(scl_philox4x32_10(ctr, key)));
}

TEST_CASE("rng: Philox4x32-10 matches the Random123 known answers on every device") {
  constexpr size_t n = std::size(kKats);
  std::vector<uint32_t> counters, keys;
  for (const Kat& kat : kKats) {
    counters.insert(counters.end(), std::begin(kat.counter.v), std::end(kat.counter.v));
    keys.insert(keys.end(), std::begin(kat.key.v), std::end(kat.key.v));
  }
  for (auto& dev : test::devices()) {
    INFO(dev->label());
    cl::Kernel k = dev->kernel("rng_probe.cl", "rng_kat");
    cl::Buffer c(dev->context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                 counters.size() * sizeof(uint32_t), counters.data());
    cl::Buffer kb(dev->context(), CL_MEM_READ_ONLY | CL_MEM_COPY_HOST_PTR,
                  keys.size() * sizeof(uint32_t), keys.data());
    cl::Buffer out(dev->context(), CL_MEM_WRITE_ONLY, n * 4 * sizeof(uint32_t));
    k.setArg(0, cl_uint(n));
    k.setArg(1, c);
    k.setArg(2, kb);
    k.setArg(3, out);
    dev->launch("rng kat", k, cl::NDRange(n));
    std::vector<uint32_t> got(n * 4);
    dev->queue().enqueueReadBuffer(out, CL_TRUE, 0, got.size() * sizeof(uint32_t), got.data());
    for (size_t i = 0; i < n; ++i) {
      INFO("vector " << i);
      CHECK(std::array<uint32_t, 4>{got[4 * i], got[4 * i + 1], got[4 * i + 2], got[4 * i + 3]} ==
            words(kKats[i].expected));
    }
  }
}

TEST_CASE("rng: host and device u32 streams are bit-identical") {
  constexpr uint32_t count = 100000;
  struct Case {
    uint64_t stream;
    uint64_t frame;
  };
  // High halves of stream and frame set too, so 64-bit argument passing is covered.
  const Case cases[] = {{kSeed, 0u}, {0xFFFFFFFF00000001ull, 0x100000002ull}};
  for (const Case& c : cases) {
    const Probe host = host_probe(c.stream, c.frame, count);
    for (auto& dev : test::devices()) {
      INFO(dev->label() << " stream " << c.stream << " frame " << c.frame);
      const Probe d = device_probe(*dev, c.stream, c.frame, count);
      size_t mismatches = 0;
      for (size_t i = 0; i < host.u32.size(); ++i) mismatches += host.u32[i] != d.u32[i];
      CHECK(mismatches == 0);
    }
  }
}

TEST_CASE("rng: different stream, frame, element and draw give different numbers") {
  // 128-bit outputs over a grid of inputs, each varying one coordinate at a
  // time around a base point plus a dense block: no two may coincide.
  std::set<std::array<uint32_t, 4>> seen;
  size_t draws = 0;
  auto add = [&](uint64_t stream, uint64_t frame, uint32_t element, uint32_t draw) {
    seen.insert(words(scl_random_u32x4(stream, frame, element, draw)));
    ++draws;
  };
  for (uint64_t stream : std::array<uint64_t, 8>{0u, 1u, 2u, 3u, 1ull << 32, (1ull << 32) + 1, kSeed, ~0ull})
    for (uint64_t frame : std::array<uint64_t, 5>{0u, 1u, 2u, 1ull << 32, (1ull << 32) + 1})
      for (uint32_t element = 0; element < 64; ++element)
        for (uint32_t draw = 0; draw < 4; ++draw) add(stream, frame, element, draw);
  CHECK(seen.size() == draws);

  // Neighbouring inputs give unrelated outputs: on average half of the 128 bits
  // differ between (..., x) and (..., x + 1) in any coordinate.
  auto hamming = [](const SclU32x4& a, const SclU32x4& b) {
    int d = 0;
    for (int j = 0; j < 4; ++j) d += std::popcount(a.v[j] ^ b.v[j]);
    return d;
  };
  constexpr int n = 2000;
  double by_stream = 0, by_stream_hi = 0, by_frame = 0, by_frame_hi = 0, by_element = 0, by_draw = 0;
  for (uint32_t i = 0; i < uint32_t(n); ++i) {
    const SclU32x4 base = scl_random_u32x4(kSeed, 40u, i, 0u);
    by_stream += hamming(base, scl_random_u32x4(kSeed ^ 1u, 40u, i, 0u));
    by_stream_hi += hamming(base, scl_random_u32x4(kSeed ^ (1ull << 32), 40u, i, 0u));
    by_frame += hamming(base, scl_random_u32x4(kSeed, 41u, i, 0u));
    by_frame_hi += hamming(base, scl_random_u32x4(kSeed, 40u + (1ull << 32), i, 0u));
    by_element += hamming(base, scl_random_u32x4(kSeed, 40u, i + 1u, 0u));
    by_draw += hamming(base, scl_random_u32x4(kSeed, 40u, i, 1u));
  }
  // Mean of n binomial(128, 1/2) counts: 64 +- sqrt(32 / n) = 0.13; allow 1.
  for (double total : {by_stream, by_stream_hi, by_frame, by_frame_hi, by_element, by_draw})
    CHECK(std::abs(total / n - 64.0) < 1.0);
}

TEST_CASE("rng: noise streams are keyed by seed, manager name and sensor name") {
  // Distinct for every (seed, manager, sensor) of a grid, including names
  // that concatenate alike ("ab" + "c" vs "a" + "bc") and seeds 0..255.
  std::set<uint64_t> streams;
  size_t count = 0;
  const std::array<std::string, 5> managers{"", "a", "ab", "car 1", "car 2"};
  for (uint64_t seed = 0; seed < 256; ++seed)
    for (const std::string& m : managers)
      for (const std::string& s : {std::string("c"), std::string("bc"), std::string("lidar"), std::string("imu")}) {
        streams.insert(noise_stream(seed, m, s));
        ++count;
      }
  CHECK(streams.size() == count);
  CHECK(noise_stream(1, "ab", "c") != noise_stream(1, "a", "bc"));
  // A pure function of its inputs (the same bytes in every process).
  static_assert(noise_stream(7, "car", "lidar") == noise_stream(7, "car", "lidar"));
  // The documented formula, recomputed here from FNV-1a and SplitMix64 by hand.
  auto fnv = [](const std::string& bytes, uint64_t h) {
    for (unsigned char c : bytes) h = (h ^ c) * 0x100000001B3ull;
    return h;
  };
  auto splitmix = [](uint64_t x) {
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
  };
  const std::string manager = "car", sensor = "lidar";
  std::string length(8, '\0');
  length[0] = char(manager.size());
  const uint64_t names = fnv(sensor, fnv(manager, fnv(length, 0xCBF29CE484222325ull)));
  CHECK(noise_stream(7, manager, sensor) == splitmix(splitmix(7) ^ names));
}

TEST_CASE("rng: unit floats are in (0, 1], uniform in mean and over 64 bins") {
  CHECK(scl_u32_to_unit_float(0u) == 0x1.0p-24f);
  CHECK(scl_u32_to_unit_float(0xFFu) == 0x1.0p-24f);   // low 8 bits dropped
  CHECK(scl_u32_to_unit_float(0x100u) == 0x1.0p-23f);
  CHECK(scl_u32_to_unit_float(0x80000000u) == 0.5f + 0x1.0p-24f);
  CHECK(scl_u32_to_unit_float(0xFFFFFFFFu) == 1.0f);

  constexpr uint32_t elements = 250000;  // 4 words each: 10^6 floats
  constexpr int bins = 64;
  std::vector<double> hist(bins, 0.0);
  double sum = 0.0;
  float lo = 2.0f, hi = -1.0f;
  for (uint32_t i = 0; i < elements; ++i) {
    const SclU32x4 r = scl_random_u32x4(kSeed + 1u, 9u, i, 0u);
    for (uint32_t w : r.v) {
      const float u = scl_u32_to_unit_float(w);
      lo = std::min(lo, u);
      hi = std::max(hi, u);
      sum += u;
      // u in (0, 1]: bin k holds (k/64, (k+1)/64].
      hist[std::min(bins - 1, int(std::ceil(double(u) * bins)) - 1)] += 1.0;
    }
  }
  const double n = 4.0 * elements;
  CHECK(lo > 0.0f);
  CHECK(hi <= 1.0f);
  const double mean = sum / n;
  INFO("mean " << mean);
  CHECK(std::abs(mean - 0.5) < 3.0 * std::sqrt(1.0 / 12.0 / n));
  double chi2 = 0.0;
  const double expected = n / bins;
  for (double h : hist) chi2 += (h - expected) * (h - expected) / expected;
  // 63 degrees of freedom: mean 63, sd sqrt(126) = 11.2. Generous: within +-6 sd.
  INFO("chi2 " << chi2);
  CHECK(chi2 < 63.0 + 6.0 * std::sqrt(126.0));
  CHECK(chi2 > 63.0 - 4.5 * std::sqrt(126.0));
}

TEST_CASE("rng: Box-Muller normals have mean 0, variance 1, skewness 0, kurtosis 3 (host)") {
  constexpr uint32_t elements = 500000;  // 2 normals each: 10^6 samples
  const Probe host = host_probe(kSeed + 4u, 123u, elements);
  check_standard_normal(host.normal);

  // scl_gaussian4 = scl_gaussian2 on words 0-1, then on words 2-3.
  for (uint32_t i = 0; i < 1000; ++i) {
    const SclU32x4 r = scl_random_u32x4(kSeed + 4u, 123u, i, 0u);
    float z4[4], a = 0.0f, b = 0.0f, c = 0.0f, d = 0.0f;
    scl_gaussian4(r, z4);
    scl_gaussian2(r, &a, &b);
    scl_box_muller(r.v[2], r.v[3], &c, &d);
    CHECK(std::array<float, 4>{z4[0], z4[1], z4[2], z4[3]} == std::array<float, 4>{a, b, c, d});
  }
}

TEST_CASE("rng: device normals are standard, reproducible, and match the host within 1e-5") {
  constexpr uint32_t elements = 500000;  // 10^6 normals
  const Probe host = host_probe(kSeed + 5u, 77u, elements);
  for (auto& dev : test::devices()) {
    INFO(dev->label());
    const Probe d = device_probe(*dev, kSeed + 5u, 77u, elements);
    CHECK(d.u32 == host.u32);
    check_standard_normal(d.normal);
    double max_diff = 0.0;
    size_t exact = 0;
    for (size_t i = 0; i < host.normal.size(); ++i) {
      max_diff = std::max(max_diff, std::abs(double(d.normal[i]) - double(host.normal[i])));
      exact += d.normal[i] == host.normal[i];
    }
    INFO("max |device - host| " << max_diff << ", " << exact << " of " << host.normal.size()
                                << " bit-identical");
    CHECK(max_diff < 1e-5);
    // Same device, same inputs: bit-identical normals (what determinism needs).
    const Probe again = device_probe(*dev, kSeed + 5u, 77u, elements);
    CHECK(std::equal(again.normal.begin(), again.normal.end(), d.normal.begin(), d.normal.end(),
                     [](float x, float y) { return std::bit_cast<uint32_t>(x) ==
                                                   std::bit_cast<uint32_t>(y); }));
  }
}
