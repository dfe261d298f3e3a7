// Host <-> device channel conversion (engine/channel_transfer.hpp).
#include "sensorcl/engine/channel_transfer.hpp"

namespace sensorcl {
namespace {

template <ChannelValue T>
void convert_into(Channel& channel, const std::vector<float>& floats) {
  std::span<T> out = channel.values<T>();
  for (size_t i = 0; i < out.size(); ++i) out[i] = static_cast<T>(device_to_host_value(floats[i], channel.type()));
}

}  // namespace

ChannelDownload enqueue_download(cl::CommandQueue& queue, const DeviceChannel& source) {
  ChannelDownload d{Channel(source.name, source.type, source.width, source.height, source.components, source.unit),
                    {}};
  if (d.channel.empty()) return d;
  float* target = nullptr;
  if (source.type == ElementType::Float32) {
    target = d.channel.floats().data();
  } else {
    d.staging.resize(source.size());
    target = d.staging.data();
  }
  queue.enqueueReadBuffer(source.buffer, CL_FALSE, 0, source.size() * sizeof(float), target);
  return d;
}

Channel finish_download(ChannelDownload&& download) {
  Channel& c = download.channel;
  switch (c.type()) {
    case ElementType::UInt8: convert_into<uint8_t>(c, download.staging); break;
    case ElementType::UInt16: convert_into<uint16_t>(c, download.staging); break;
    case ElementType::UInt32: convert_into<uint32_t>(c, download.staging); break;
    case ElementType::Float64: convert_into<double>(c, download.staging); break;
    case ElementType::Float32: break;  // read in place
  }
  return std::move(c);
}

std::vector<float> device_values(const Channel& channel) {
  if (channel.holds<float>()) return {channel.floats().begin(), channel.floats().end()};
  std::vector<float> out(channel.size());
  for (size_t i = 0; i < out.size(); ++i) out[i] = host_to_device_value(channel.value(i), channel.type());
  return out;
}

}  // namespace sensorcl
