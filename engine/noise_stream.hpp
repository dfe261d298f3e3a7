#pragma once
// The identity of a sensor's random numbers.
//
// Every stochastic effect of a sensor draws from Philox keyed by its noise
// stream (kernels/philox.h):
//
//   stream = mix64(mix64(seed) ^ fnv1a64(len(manager) | manager | sensor))
//
// seed is the run's ManagerOptions::seed, manager its ManagerOptions::name
// (a vehicle's name, say; "" by default) and sensor the sensor's name, unique
// within its manager. So a sensor's noise depends only on names the user
// chose: adding, removing or reordering other sensors changes nothing, two
// managers with different names never share noise, and the same names and
// seed give the same bytes on any number of devices, threads or processes.
// mix64 is the SplitMix64 finaliser (a bijection): for fixed names, distinct
// seeds give distinct streams.
#include <cstdint>
#include <string_view>

namespace sensorcl {

constexpr uint64_t mix64(uint64_t x) {
  x ^= x >> 30;
  x *= 0xBF58476D1CE4E5B9ull;
  x ^= x >> 27;
  x *= 0x94D049BB133111EBull;
  x ^= x >> 31;
  return x;
}

constexpr uint64_t fnv1a64(std::string_view bytes, uint64_t h = 0xCBF29CE484222325ull) {
  for (char c : bytes) {
    h ^= static_cast<uint8_t>(c);
    h *= 0x100000001B3ull;
  }
  return h;
}

constexpr uint64_t noise_stream(uint64_t seed, std::string_view manager, std::string_view sensor) {
  // The manager's length goes first, so ("ab", "c") and ("a", "bc") differ.
  uint64_t h = 0xCBF29CE484222325ull;
  for (uint64_t n = manager.size(), i = 0; i < 8; ++i, n >>= 8) {
    h ^= n & 0xFF;
    h *= 0x100000001B3ull;
  }
  return mix64(mix64(seed) ^ fnv1a64(sensor, fnv1a64(manager, h)));
}

}  // namespace sensorcl
