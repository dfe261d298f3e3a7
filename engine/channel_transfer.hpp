#pragma once
// Channels between host and device: device buffers hold floats only (every
// kernel is written once, in float), host Channels hold their declared type
// (engine/frame.hpp). The download reads the floats and converts them by
// device_to_host_value(); the upload converts back by host_to_device_value().
// Float32 channels are read straight into the Channel, without a copy.
// Internal to the library (not installed).
#include <vector>

#include "sensorcl/engine/device_frame.hpp"

namespace sensorcl {

// A channel on its way from the device: the Channel of the declared type
// and, unless that is float32, the floats the read lands in. Moving it keeps
// both buffers where they are (the pending read writes there).
struct ChannelDownload {
  Channel channel;
  std::vector<float> staging;
};

// Enqueues the non-blocking read of `source` on `queue`.
ChannelDownload enqueue_download(cl::CommandQueue& queue, const DeviceChannel& source);
// Once the read has completed: the channel with the staged floats converted.
Channel finish_download(ChannelDownload&& download);

// The floats a device buffer of `channel` holds.
std::vector<float> device_values(const Channel& channel);

}  // namespace sensorcl
