// Typed channels (engine/base/channel.hpp).
#include "sensorcl/engine/base/channel.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace sensorcl {
namespace {

double type_maximum(ElementType type) {
  switch (type) {
    case ElementType::UInt8: return std::numeric_limits<uint8_t>::max();
    case ElementType::UInt16: return std::numeric_limits<uint16_t>::max();
    case ElementType::UInt32: return std::numeric_limits<uint32_t>::max();
    default: return std::numeric_limits<double>::infinity();
  }
}

bool is_unsigned(ElementType type) { return type != ElementType::Float32 && type != ElementType::Float64; }

}  // namespace

const char* element_type_name(ElementType type) {
  switch (type) {
    case ElementType::UInt8: return "uint8";
    case ElementType::UInt16: return "uint16";
    case ElementType::UInt32: return "uint32";
    case ElementType::Float32: return "float32";
    case ElementType::Float64: return "float64";
  }
  return "unknown";
}

size_t element_size(ElementType type) {
  switch (type) {
    case ElementType::UInt8: return 1;
    case ElementType::UInt16: return 2;
    case ElementType::UInt32:
    case ElementType::Float32: return 4;
    case ElementType::Float64: return 8;
  }
  return 0;
}

double device_to_host_value(float v, ElementType type) {
  if (!is_unsigned(type)) return v;
  if (type == ElementType::UInt32 && v < 0) return kNoId;  // the kernels' -1: no id
  if (!(v > 0)) return 0;                                   // NaN too: no integral meaning
  return std::min(std::nearbyint(double(v)), type_maximum(type));
}

float host_to_device_value(double v, ElementType type) {
  if (type == ElementType::UInt32 && v == kNoId) return -1.0f;
  return static_cast<float>(v);
}

Channel::Channel(std::string name, ElementType type, uint32_t width, uint32_t height, uint32_t components,
                 std::string unit)
    : name(std::move(name)), width(width), height(height), components(components), unit(std::move(unit)) {
  const size_t n = size_t(width) * height * components;
  switch (type) {
    case ElementType::UInt8: storage_ = std::vector<uint8_t>(n); break;
    case ElementType::UInt16: storage_ = std::vector<uint16_t>(n); break;
    case ElementType::UInt32: storage_ = std::vector<uint32_t>(n); break;
    case ElementType::Float32: storage_ = std::vector<float>(n); break;
    case ElementType::Float64: storage_ = std::vector<double>(n); break;
  }
}

size_t Channel::size() const {
  return std::visit([](const auto& v) { return v.size(); }, storage_);
}

const void* Channel::data() const {
  return std::visit([](const auto& v) -> const void* { return v.data(); }, storage_);
}

void* Channel::data() {
  return std::visit([](auto& v) -> void* { return v.data(); }, storage_);
}

double Channel::value(size_t i) const {
  if (i >= size())
    throw Error("value " + std::to_string(i) + " of " + std::to_string(size()) + " asked for", "channel '" + name + "'");
  return std::visit([i](const auto& v) { return static_cast<double>(v[i]); }, storage_);
}

void Channel::check_shape() const {
  const size_t expected = size_t(width) * height * components;
  if (size() != expected)
    throw Error(std::to_string(size()) + " values for " + std::to_string(width) + " x " + std::to_string(height) +
                    " x " + std::to_string(components),
                "channel '" + name + "'");
}

void Channel::type_mismatch(ElementType asked) const {
  throw Error(std::string("read as ") + element_type_name(asked) + ", but it holds " + element_type_name(type()),
              "channel '" + name + "'");
}

}  // namespace sensorcl
