// McapWriter: records as bytes, chunks, indexes and the summary (layout at
// the top of mcap_writer.hpp).
#include "sensorcl/engine/base/mcap_writer.hpp"

#include <algorithm>
#include <array>
#include <cstring>
#include <limits>

#include <zstd.h>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/version.hpp"

namespace sensorcl {

namespace {

constexpr std::array<uint8_t, 8> kMagic = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};

enum Opcode : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// Little-endian serialisation of the spec's field types into a byte vector.
struct Bytes {
  std::vector<uint8_t> b;
  // Room for n more bytes. Not inlined: GCC 12's -Wstringop-overflow and
  // -Warray-bounds misread the inlined vector growth of a few bytes.
  [[gnu::noinline]] uint8_t* grow(size_t n) {
    const size_t at = b.size();
    b.resize(at + n);
    return b.data() + at;
  }
  template <class T>
  void uint(T v) {
    uint8_t* p = grow(sizeof(T));
    for (size_t i = 0; i < sizeof(T); ++i) p[i] = static_cast<uint8_t>(v >> (8 * i));
  }
  void u8(uint8_t v) { uint(v); }
  void u16(uint16_t v) { uint(v); }
  void u32(uint32_t v) { uint(v); }
  void u64(uint64_t v) { uint(v); }
  void raw(const void* data, size_t n) {
    if (n) std::memcpy(grow(n), data, n);
  }
  void raw(std::span<const uint8_t> s) { raw(s.data(), s.size()); }
  void raw(std::string_view s) { raw(s.data(), s.size()); }
  // String and uint32 length-prefixed Bytes.
  void str(std::string_view s) {
    u32(static_cast<uint32_t>(s.size()));
    raw(s);
  }
  // A Map or Array: uint32 byte length of what `fill` appends.
  template <class F>
  void prefixed(F&& fill) {
    Bytes inner;
    fill(inner);
    u32(static_cast<uint32_t>(inner.b.size()));
    raw(inner.b);
  }
};

std::vector<uint8_t> record(uint8_t opcode, const std::vector<uint8_t>& content) {
  Bytes r;
  r.u8(opcode);
  r.u64(content.size());
  r.raw(content);
  return std::move(r.b);
}

const std::array<uint32_t, 256>& crc_table() {
  static const std::array<uint32_t, 256> table = [] {
    std::array<uint32_t, 256> t{};
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[i] = c;
    }
    return t;
  }();
  return table;
}

std::string default_library() { return std::string("sensorcl ") + SENSORCL_VERSION_STRING; }

}  // namespace

uint32_t mcap_crc32(std::span<const uint8_t> bytes, uint32_t crc) {
  const auto& table = crc_table();
  crc = ~crc;
  for (uint8_t byte : bytes) crc = table[(crc ^ byte) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

McapWriter::McapWriter(std::filesystem::path path, McapWriterOptions options)
    : path_(std::move(path)), options_(std::move(options)) {
  if (options_.compression != "" && options_.compression != "zstd")
    throw Error("unknown MCAP compression '" + options_.compression + "' (\"\" or \"zstd\")", path_.string());
  if (options_.zstd_level < 1 || options_.zstd_level > 19)
    throw Error("zstd_level must be 1 .. 19, got " + std::to_string(options_.zstd_level), path_.string());
  if (options_.chunk_bytes == 0) throw Error("chunk_bytes must be > 0", path_.string());
  if (options_.library.empty()) options_.library = default_library();
  out_.open(path_, std::ios::binary | std::ios::trunc);
  if (!out_) throw Error("cannot open for writing", path_.string());
  open_ = true;
  put(kMagic);
  Bytes header;
  header.str(options_.profile);
  header.str(options_.library);
  put_record(kHeader, header.b);
}

McapWriter::~McapWriter() {
  try {
    close();
  } catch (...) {
    // close() reports errors; a destructor must not throw.
  }
}

void McapWriter::check_open(const char* what) const {
  if (!open_) throw Error(std::string(what) + " after close()", path_.string());
}

void McapWriter::put(std::span<const uint8_t> bytes) {
  out_.write(reinterpret_cast<const char*>(bytes.data()), static_cast<std::streamsize>(bytes.size()));
  if (!out_) {
    open_ = false;
    throw Error("write failed", path_.string());
  }
  offset_ += bytes.size();
  if (!data_ended_) data_crc_ = mcap_crc32(bytes, data_crc_);
  if (in_summary_) summary_crc_ = mcap_crc32(bytes, summary_crc_);
}

void McapWriter::put_record(uint8_t opcode, const std::vector<uint8_t>& content) { put(record(opcode, content)); }

uint16_t McapWriter::add_schema(std::string_view name, std::string_view encoding, std::string_view data) {
  check_open("add_schema");
  if (schemas_.size() >= std::numeric_limits<uint16_t>::max()) throw Error("too many schemas", path_.string());
  const auto id = static_cast<uint16_t>(schemas_.size() + 1);
  Bytes s;
  s.u16(id);
  s.str(name);
  s.str(encoding);
  s.str(data);
  schemas_.push_back(s.b);
  const auto r = record(kSchema, s.b);
  chunk_.insert(chunk_.end(), r.begin(), r.end());
  stats_.schema_count = id;
  return id;
}

uint16_t McapWriter::add_channel(uint16_t schema_id, std::string_view topic, std::string_view message_encoding,
                                 const std::map<std::string, std::string>& metadata) {
  check_open("add_channel");
  if (schema_id > schemas_.size())
    throw Error("add_channel '" + std::string(topic) + "': unknown schema id " + std::to_string(schema_id),
                path_.string());
  if (channels_.size() > std::numeric_limits<uint16_t>::max()) throw Error("too many channels", path_.string());
  const auto id = static_cast<uint16_t>(channels_.size());
  Bytes c;
  c.u16(id);
  c.u16(schema_id);
  c.str(topic);
  c.str(message_encoding);
  c.prefixed([&](Bytes& m) {
    for (const auto& [key, value] : metadata) m.str(key), m.str(value);  // std::map: sorted keys
  });
  channels_.push_back(c.b);
  const auto r = record(kChannel, c.b);
  chunk_.insert(chunk_.end(), r.begin(), r.end());
  stats_.channel_count = static_cast<uint32_t>(channels_.size());
  stats_.channel_message_counts[id] = 0;
  return id;
}

void McapWriter::write(uint16_t channel_id, uint32_t sequence, uint64_t log_time_ns, uint64_t publish_time_ns,
                       std::span<const uint8_t> data) {
  check_open("write");
  if (channel_id >= channels_.size())
    throw Error("write: unknown channel id " + std::to_string(channel_id), path_.string());
  chunk_index_[channel_id].push_back({log_time_ns, chunk_.size()});
  Bytes m;
  m.u8(kMessage);
  m.u64(2 + 4 + 8 + 8 + data.size());
  m.u16(channel_id);
  m.u32(sequence);
  m.u64(log_time_ns);
  m.u64(publish_time_ns);
  m.raw(data);
  chunk_.insert(chunk_.end(), m.b.begin(), m.b.end());
  chunk_start_ = chunk_has_messages_ ? std::min(chunk_start_, log_time_ns) : log_time_ns;
  chunk_end_ = chunk_has_messages_ ? std::max(chunk_end_, log_time_ns) : log_time_ns;
  chunk_has_messages_ = true;
  stats_.message_start_time = stats_.message_count ? std::min(stats_.message_start_time, log_time_ns) : log_time_ns;
  stats_.message_end_time = stats_.message_count ? std::max(stats_.message_end_time, log_time_ns) : log_time_ns;
  ++stats_.message_count;
  ++stats_.channel_message_counts[channel_id];
  if (chunk_.size() >= options_.chunk_bytes) flush_chunk();
}

std::vector<uint8_t> McapWriter::compress(const std::vector<uint8_t>& records) const {
  if (options_.compression.empty()) return records;
  std::vector<uint8_t> out(ZSTD_compressBound(records.size()));
  const size_t n = ZSTD_compress(out.data(), out.size(), records.data(), records.size(), options_.zstd_level);
  if (ZSTD_isError(n)) throw Error(std::string("zstd: ") + ZSTD_getErrorName(n), path_.string());
  out.resize(n);
  return out;
}

// The open chunk as a Chunk record, then its Message Index records.
void McapWriter::flush_chunk() {
  if (chunk_.empty()) return;
  const std::vector<uint8_t> packed = compress(chunk_);
  Bytes c;
  c.u64(chunk_has_messages_ ? chunk_start_ : 0);
  c.u64(chunk_has_messages_ ? chunk_end_ : 0);
  c.u64(chunk_.size());
  c.u32(mcap_crc32(chunk_));
  c.str(options_.compression);
  c.u64(packed.size());
  c.raw(packed);
  ChunkIndex index{chunk_has_messages_ ? chunk_start_ : 0, chunk_has_messages_ ? chunk_end_ : 0, offset_, 0, {},
                   0, packed.size(), chunk_.size()};
  put_record(kChunk, c.b);
  index.length = offset_ - index.offset;
  const uint64_t indexes_start = offset_;
  for (const auto& channel_entries : chunk_index_) {  // no structured binding: lambdas of clang < 16
    const uint16_t channel = channel_entries.first;
    const auto& entries = channel_entries.second;
    Bytes m;
    m.u16(channel);
    m.prefixed([&](Bytes& a) {
      for (const auto& [time, at] : entries) a.u64(time), a.u64(at);
    });
    index.index_offsets[channel] = offset_;
    put_record(kMessageIndex, m.b);
  }
  index.index_length = offset_ - indexes_start;
  chunk_indexes_.push_back(std::move(index));
  ++stats_.chunk_count;
  chunk_.clear();
  chunk_index_.clear();
  chunk_has_messages_ = false;
}

void McapWriter::write_summary() {
  const uint64_t summary_start = offset_;
  in_summary_ = true;
  std::vector<std::tuple<uint8_t, uint64_t, uint64_t>> groups;  // opcode, start, length
  auto group = [&](uint8_t opcode, const std::vector<std::vector<uint8_t>>& contents) {
    if (contents.empty()) return;
    const uint64_t start = offset_;
    for (const auto& c : contents) put_record(opcode, c);
    groups.emplace_back(opcode, start, offset_ - start);
  };
  group(kSchema, schemas_);
  group(kChannel, channels_);
  Bytes s;
  s.u64(stats_.message_count);
  s.u16(stats_.schema_count);
  s.u32(stats_.channel_count);
  s.u32(0);  // attachments
  s.u32(0);  // metadata
  s.u32(stats_.chunk_count);
  s.u64(stats_.message_start_time);
  s.u64(stats_.message_end_time);
  s.prefixed([&](Bytes& m) {
    for (const auto& [channel, count] : stats_.channel_message_counts) m.u16(channel), m.u64(count);
  });
  group(kStatistics, {s.b});
  std::vector<std::vector<uint8_t>> indexes;
  for (const ChunkIndex& i : chunk_indexes_) {
    Bytes c;
    c.u64(i.start_time);
    c.u64(i.end_time);
    c.u64(i.offset);
    c.u64(i.length);
    c.prefixed([&](Bytes& m) {
      for (const auto& [channel, at] : i.index_offsets) m.u16(channel), m.u64(at);
    });
    c.u64(i.index_length);
    c.str(options_.compression);
    c.u64(i.compressed_size);
    c.u64(i.uncompressed_size);
    indexes.push_back(std::move(c.b));
  }
  group(kChunkIndex, indexes);

  const uint64_t offsets_start = offset_;
  for (const auto& [opcode, start, length] : groups) {
    Bytes o;
    o.u8(opcode);
    o.u64(start);
    o.u64(length);
    put_record(kSummaryOffset, o.b);
  }
  // The summary CRC covers the summary, the offsets and the footer up to its CRC.
  Bytes footer;
  footer.u8(kFooter);
  footer.u64(8 + 8 + 4);
  footer.u64(summary_start);
  footer.u64(offsets_start);
  put(footer.b);
  in_summary_ = false;
  Bytes crc;
  crc.u32(summary_crc_);
  put(crc.b);
}

void McapWriter::close() {
  if (!open_) return;
  flush_chunk();
  Bytes end;
  end.u32(data_crc_);
  data_ended_ = true;
  put_record(kDataEnd, end.b);
  write_summary();
  put(kMagic);
  out_.close();
  open_ = false;
  if (out_.fail()) throw Error("close failed", path_.string());
}

uint64_t McapWriter::message_count(uint16_t channel_id) const {
  const auto it = stats_.channel_message_counts.find(channel_id);
  return it == stats_.channel_message_counts.end() ? 0 : it->second;
}

}  // namespace sensorcl
