#pragma once
/* McapWriter - a small, general writer of MCAP files (https://mcap.dev/spec),
 * the container Foxglove, Rerun and rosbag2 read. It knows records, not
 * message encodings: sensors/ros2_messages.hpp makes the ROS 2 payloads and
 * sensors/mcap_recorder.hpp the topics of a SensorCL run.
 *
 * | option       | default  | meaning                                                     |
 * |--------------|----------|-------------------------------------------------------------|
 * | profile      | "ros2"   | Header profile (MCAP's well-known profiles: "ros2", "ros1", "" ) |
 * | library      | "sensorcl <version>" | Header library string                         |
 * | compression  | ""       | chunk compression: "" (none) or "zstd" (libzstd)            |
 * | zstd_level   | 3        | zstd level, 1 .. 19                                         |
 * | chunk_bytes  | 1 MiB    | a chunk is closed once its uncompressed records reach this  |
 *
 * File layout (every record: opcode uint8, content length uint64, content):
 *
 *   magic  Header
 *   Chunk  MessageIndex...      repeated: Schema, Channel and Message records go
 *   Chunk  MessageIndex...      into the open chunk in call order; one Message
 *   ...                         Index per channel with messages in it follows each chunk
 *   DataEnd                     CRC32 of every byte from the file start to here
 *   Schema...  Channel...  Statistics  ChunkIndex...     the summary, grouped by opcode
 *   SummaryOffset...            one per summary group
 *   Footer  magic               summary start, summary offset start, CRC32 of the
 *                               summary through the footer's second field
 *
 * Each chunk carries the CRC32 of its uncompressed records; each Chunk Index
 * gives the chunk's offset and length, the offsets of its Message Indexes and
 * its sizes, so readers can seek. Message Index offsets are relative to the
 * start of the chunk's uncompressed records and point at Message records.
 *
 * Determinism: no clock and no address is ever written; the same calls give
 * the same bytes (with zstd: the same libzstd version and level).
 *
 * Errors: an I/O failure, an unknown schema or channel id, an unknown
 * compression, a write or an add after close() throw sensorcl::Error whose
 * where() is the file's path. The destructor closes an open file but
 * swallows errors: call close() to learn of them.
 *
 *   McapWriter w("run.mcap", {.compression = "zstd"});
 *   const uint16_t s = w.add_schema("std_msgs/msg/String", "ros2msg", "string data");
 *   const uint16_t c = w.add_channel(s, "/chatter", "cdr");
 *   w.write(c, 0, 1'000'000'000, 1'000'000'000, bytes);
 *   w.close();
 */
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <map>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sensorcl/engine/base/export.hpp"

namespace sensorcl {

struct SENSORCL_API McapWriterOptions {
  std::string profile = "ros2";
  std::string compression = {};  // "" or "zstd"
  uint64_t chunk_bytes = 1u << 20;
  int zstd_level = 3;
  std::string library = {};  // empty: "sensorcl <version>"
};

// What the Statistics record says (also the writer's running counts).
struct SENSORCL_API McapStatistics {
  uint64_t message_count = 0;
  uint16_t schema_count = 0;
  uint32_t channel_count = 0;
  uint32_t chunk_count = 0;
  uint64_t message_start_time = 0;  // ns; 0 without messages
  uint64_t message_end_time = 0;
  std::map<uint16_t, uint64_t> channel_message_counts;
};

// CRC-32 (IEEE 802.3, zlib's), continued from `crc` (0 to start).
SENSORCL_API uint32_t mcap_crc32(std::span<const uint8_t> bytes, uint32_t crc = 0);

class SENSORCL_API McapWriter {
public:
  // Opens (truncates) `path` and writes the magic and the Header.
  explicit McapWriter(std::filesystem::path path, McapWriterOptions options = {});
  ~McapWriter();
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // Ids from 1 (schema) and 0 (channel) up, in call order.
  uint16_t add_schema(std::string_view name, std::string_view encoding, std::string_view data);
  // schema_id 0: no schema; another must come from add_schema().
  uint16_t add_channel(uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                       const std::map<std::string, std::string>& metadata = {});
  // One Message record; times in nanoseconds.
  void write(uint16_t channel_id, uint32_t sequence, uint64_t log_time_ns, uint64_t publish_time_ns,
             std::span<const uint8_t> data);
  // Closes the open chunk, writes DataEnd, the summary and the Footer. A
  // second call does nothing.
  void close();

  bool is_open() const { return open_; }
  const std::filesystem::path& path() const { return path_; }
  const McapStatistics& statistics() const { return stats_; }
  uint64_t message_count(uint16_t channel_id) const;

private:
  struct ChunkIndex {
    uint64_t start_time, end_time, offset, length;
    std::map<uint16_t, uint64_t> index_offsets;
    uint64_t index_length, compressed_size, uncompressed_size;
  };
  void check_open(const char* what) const;
  void put(std::span<const uint8_t> bytes);
  void put_record(uint8_t opcode, const std::vector<uint8_t>& content);
  void flush_chunk();
  std::vector<uint8_t> compress(const std::vector<uint8_t>& records) const;
  void write_summary();

  std::filesystem::path path_;
  McapWriterOptions options_;
  std::ofstream out_;
  bool open_ = false;
  uint64_t offset_ = 0;    // bytes written so far
  uint32_t data_crc_ = 0;  // CRC32 of the data section so far
  bool data_ended_ = false;
  uint32_t summary_crc_ = 0;  // CRC32 of the summary so far
  bool in_summary_ = false;

  std::vector<std::vector<uint8_t>> schemas_, channels_;  // record contents, by id
  std::vector<uint8_t> chunk_;                            // uncompressed records of the open chunk
  std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> chunk_index_;  // channel -> (log time, offset)
  uint64_t chunk_start_ = 0, chunk_end_ = 0;
  bool chunk_has_messages_ = false;
  std::vector<ChunkIndex> chunk_indexes_;
  McapStatistics stats_;
};

}  // namespace sensorcl
