#pragma once
// A channel of sensor data: a named, typed, row-major array.
//
// Channels. Every channel has an element type (uint8, uint16, uint32,
// float32, float64) and a unit, and holds width x height elements of
// `components` interleaved values, row-major. Its values are reached through
// the typed accessors, which throw sensorcl::Error on a type mismatch:
//
//   const Channel& range = frame.channel("range");   // float32, "m"
//   float r = range.at<float>(x, y);
//   std::span<const uint8_t> rgba = frame.channel("rgba8").values<uint8_t>();
//   double lat = frame.channel("latitude").at<double>(0, 0);
//
// Units are SI-style strings: "m", "s", "m/s^2", "rad/s", "T", "deg", "1"
// (dimensionless: ratios, codes, ids). A channel whose components differ in
// unit lists one unit per component, comma-separated ("m,m,m,1,1,s,1,1" for
// the lidar's points). An empty unit means unstated (a user's own channel).
//
// On the device, every channel is float (the kernels are written once, in
// float); the download converts to the channel's declared host type
// (DeviceChannel::type, engine/device_frame.hpp) by device_to_host_value() below,
// which is exact for the integral values the kernels write (ids, 0..255).
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/export.hpp"

namespace sensorcl {

enum class ElementType : uint8_t { UInt8, UInt16, UInt32, Float32, Float64 };

// "uint8", "uint16", "uint32", "float32", "float64".
SENSORCL_API const char* element_type_name(ElementType type);
// Bytes of one value: 1, 2, 4, 4, 8.
SENSORCL_API size_t element_size(ElementType type);

// The C++ types a channel can hold.
template <class T>
concept ChannelValue = std::is_same_v<T, uint8_t> || std::is_same_v<T, uint16_t> || std::is_same_v<T, uint32_t> ||
                       std::is_same_v<T, float> || std::is_same_v<T, double>;

template <ChannelValue T>
constexpr ElementType element_type_of() {
  if constexpr (std::is_same_v<T, uint8_t>) return ElementType::UInt8;
  else if constexpr (std::is_same_v<T, uint16_t>) return ElementType::UInt16;
  else if constexpr (std::is_same_v<T, uint32_t>) return ElementType::UInt32;
  else if constexpr (std::is_same_v<T, float>) return ElementType::Float32;
  else return ElementType::Float64;
}

// A device float as a host value of `type`: floats unchanged (float64
// widened); uint32 (ids): a negative value (the kernels' -1, "no hit")
// becomes kNoId; uint8, uint16, uint32: anything else is rounded to nearest
// and clamped to the type's range (NaN 0) - exact for the integral values
// kernels write (ids up to 2^24, bytes). host_to_device_value() is its
// inverse on those values (kNoId back to -1).
SENSORCL_API double device_to_host_value(float v, ElementType type);
SENSORCL_API float host_to_device_value(double v, ElementType type);

// The uint32 id of "nothing": a camera pixel that hit no instance.
constexpr uint32_t kNoId = 0xFFFFFFFFu;

class SENSORCL_API Channel {
public:
  std::string name;
  uint32_t width = 0;       // elements per row (image width, points)
  uint32_t height = 1;      // rows (image height; 1 for lists)
  uint32_t components = 1;  // values per element
  std::string unit;         // see the top of the file

  Channel() = default;  // empty, float32
  // width x height x components zeros of `type`.
  Channel(std::string name, ElementType type, uint32_t width, uint32_t height, uint32_t components,
          std::string unit = {});
  // Takes `values` (row-major, width * height * components of them; another
  // count throws sensorcl::Error naming the channel).
  template <ChannelValue T>
  Channel(std::string name, uint32_t width, uint32_t height, uint32_t components, std::vector<T> values,
          std::string unit = {})
      : name(std::move(name)), width(width), height(height), components(components), unit(std::move(unit)),
        storage_(std::move(values)) {
    check_shape();
  }

  ElementType type() const { return static_cast<ElementType>(storage_.index()); }
  template <ChannelValue T>
  bool holds() const {
    return std::holds_alternative<std::vector<T>>(storage_);
  }
  // Values held (width * height * components for a well-formed channel).
  size_t size() const;
  size_t byte_size() const { return size() * element_size(type()); }
  bool empty() const { return size() == 0; }
  const void* data() const;
  void* data();

  // The values as T; sensorcl::Error (where: the channel) unless T is the
  // channel's element type.
  template <ChannelValue T>
  std::span<T> values() {
    return std::span<T>(storage<T>());
  }
  template <ChannelValue T>
  std::span<const T> values() const {
    return std::span<const T>(storage<T>());
  }
  std::span<float> floats() { return values<float>(); }
  std::span<const float> floats() const { return values<float>(); }

  // Value (x, y, component c), type-checked like values<T>() (float unless
  // told: the type of most channels); no bounds check.
  template <ChannelValue T = float>
  T at(uint32_t x, uint32_t y, uint32_t c = 0) const {
    return values<T>()[(size_t(y) * width + x) * components + c];
  }
  // Value i (row-major, component-minor) of any type, as double: for code
  // that reads every type alike (writers, tests). i >= size() throws sensorcl::Error.
  double value(size_t i) const;

  // Throws sensorcl::Error unless size() == width * height * components.
  void check_shape() const;

  // Same name, unit, shape, type and values (NaN never equals, as in float).
  friend bool operator==(const Channel&, const Channel&) = default;

private:
  template <ChannelValue T>
  const std::vector<T>& storage() const {
    if (auto* v = std::get_if<std::vector<T>>(&storage_)) return *v;
    type_mismatch(element_type_of<T>());
  }
  template <ChannelValue T>
  std::vector<T>& storage() {
    if (auto* v = std::get_if<std::vector<T>>(&storage_)) return *v;
    type_mismatch(element_type_of<T>());
  }
  [[noreturn]] void type_mismatch(ElementType asked) const;

  // Alternatives in ElementType order: index() is the type.
  std::variant<std::vector<uint8_t>, std::vector<uint16_t>, std::vector<uint32_t>, std::vector<float>,
               std::vector<double>>
      storage_{std::vector<float>{}};
};

}  // namespace sensorcl
