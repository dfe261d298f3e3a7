#pragma once
// A small MCAP reader for the tests, written from the spec
// (https://mcap.dev/spec) independently of engine/base/mcap_writer.cpp: its
// own CRC-32 (bitwise), its own field parsing. It reads the whole file,
// checks the magic, the record framing, every chunk's CRC, the data-section
// and summary CRCs, and keeps every record with its file offset.
#include <doctest/doctest.h>

#include <cstdint>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <map>
#include <string>
#include <vector>

#include <zstd.h>

namespace mcap_test {

inline uint32_t crc32_bitwise(const uint8_t* p, size_t n) {
  uint32_t crc = 0xFFFFFFFFu;
  for (size_t i = 0; i < n; ++i) {
    crc ^= p[i];
    for (int k = 0; k < 8; ++k) crc = (crc >> 1) ^ (0xEDB88320u & (0u - (crc & 1u)));
  }
  return ~crc;
}

// Sequential little-endian field reader over a byte range.
struct Cursor {
  const uint8_t* p;
  size_t n, at = 0;
  template <class T>
  T uint() {
    REQUIRE(at + sizeof(T) <= n);
    T v = 0;
    for (size_t i = 0; i < sizeof(T); ++i) v |= T(p[at + i]) << (8 * i);
    at += sizeof(T);
    return v;
  }
  uint8_t u8() { return uint<uint8_t>(); }
  uint16_t u16() { return uint<uint16_t>(); }
  uint32_t u32() { return uint<uint32_t>(); }
  uint64_t u64() { return uint<uint64_t>(); }
  std::string str() {
    const uint32_t len = u32();
    REQUIRE(at + len <= n);
    std::string s(reinterpret_cast<const char*>(p + at), len);
    at += len;
    return s;
  }
  std::vector<uint8_t> bytes(size_t len) {
    REQUIRE(at + len <= n);
    std::vector<uint8_t> b(p + at, p + at + len);
    at += len;
    return b;
  }
  bool done() const { return at == n; }
};

struct Record {
  uint8_t opcode = 0;
  uint64_t offset = 0;  // of the opcode, from the file start (or the chunk's records)
  uint64_t length = 0;  // of the whole record: 9 + content
  std::vector<uint8_t> content;
  Cursor cursor() const { return Cursor{content.data(), content.size()}; }
};

// Records of a byte range (a file's sections, or a chunk's records).
inline std::vector<Record> parse_records(const uint8_t* p, size_t n, uint64_t base) {
  std::vector<Record> out;
  size_t at = 0;
  while (at < n) {
    Cursor c{p + at, n - at};
    Record r;
    r.opcode = c.u8();
    const uint64_t len = c.u64();
    REQUIRE(len <= n - at - 9);
    r.content = c.bytes(len);
    r.offset = base + at;
    r.length = 9 + len;
    at += r.length;
    out.push_back(std::move(r));
  }
  return out;
}

struct Message {
  uint16_t channel;
  uint32_t sequence;
  uint64_t log_time, publish_time;
  std::vector<uint8_t> data;
};
inline Message parse_message(const Record& r) {
  REQUIRE(r.opcode == 0x05);
  Cursor c = r.cursor();
  Message m{c.u16(), c.u32(), c.u64(), c.u64(), {}};
  m.data.assign(r.content.begin() + 22, r.content.end());
  return m;
}

struct Chunk {
  uint64_t start_time, end_time, uncompressed_size;
  uint32_t crc;
  std::string compression;
  std::vector<uint8_t> records;  // uncompressed
};
inline Chunk parse_chunk(const Record& r) {
  Cursor c = r.cursor();
  Chunk k;
  k.start_time = c.u64();
  k.end_time = c.u64();
  k.uncompressed_size = c.u64();
  k.crc = c.u32();
  k.compression = c.str();
  const uint64_t size = c.u64();
  std::vector<uint8_t> packed = c.bytes(size);
  CHECK(c.done());
  if (k.compression.empty()) {
    k.records = std::move(packed);
  } else {
    REQUIRE(k.compression == "zstd");
    k.records.resize(k.uncompressed_size);
    const size_t got = ZSTD_decompress(k.records.data(), k.records.size(), packed.data(), packed.size());
    REQUIRE(!ZSTD_isError(got));
    REQUIRE(got == k.uncompressed_size);
  }
  REQUIRE(k.records.size() == k.uncompressed_size);
  CHECK(k.crc == crc32_bitwise(k.records.data(), k.records.size()));
  return k;
}

struct File {
  std::vector<uint8_t> bytes;
  std::string profile, library;
  std::vector<Record> data;     // data section records, DataEnd last
  std::vector<Record> summary;  // summary and summary-offset records
  uint64_t summary_start = 0, summary_offset_start = 0;
  uint32_t summary_crc = 0, data_crc = 0;
  std::map<uint16_t, std::string> topics;  // channel id -> topic, from the summary
  std::map<uint16_t, uint16_t> channel_schema;
  std::map<uint16_t, std::pair<std::string, std::string>> schemas;  // id -> (name, encoding)
  std::map<uint16_t, std::map<std::string, std::string>> channel_metadata;
  std::vector<Message> messages;  // every message of every chunk, file order
};

inline std::map<std::string, std::string> parse_string_map(Cursor& c) {
  const uint32_t len = c.u32();
  Cursor m{c.p + c.at, len};
  c.at += len;
  std::map<std::string, std::string> out;
  while (!m.done()) {
    std::string k = m.str();
    out[k] = m.str();
  }
  return out;
}

// Reads and checks a whole file (framing, magic, CRCs); REQUIRE/CHECK inside.
inline File read(const std::filesystem::path& path) {
  File f;
  std::ifstream in(path, std::ios::binary);
  REQUIRE(in);
  f.bytes.assign(std::istreambuf_iterator<char>(in), {});
  const uint8_t magic[8] = {0x89, 'M', 'C', 'A', 'P', 0x30, '\r', '\n'};
  REQUIRE(f.bytes.size() >= 16 + 9 + 20);
  REQUIRE(std::memcmp(f.bytes.data(), magic, 8) == 0);
  REQUIRE(std::memcmp(f.bytes.data() + f.bytes.size() - 8, magic, 8) == 0);
  std::vector<Record> all = parse_records(f.bytes.data() + 8, f.bytes.size() - 16, 8);
  REQUIRE(all.size() >= 3);
  REQUIRE(all.front().opcode == 0x01);
  {
    Cursor c = all.front().cursor();
    f.profile = c.str();
    f.library = c.str();
  }
  const Record& footer = all.back();
  REQUIRE(footer.opcode == 0x02);
  Cursor fc = footer.cursor();
  f.summary_start = fc.u64();
  f.summary_offset_start = fc.u64();
  f.summary_crc = fc.u32();
  bool data = true;
  for (size_t i = 1; i + 1 < all.size(); ++i) {
    if (data) f.data.push_back(all[i]);
    else f.summary.push_back(all[i]);
    if (all[i].opcode == 0x0F) {
      data = false;
      Cursor c = all[i].cursor();
      f.data_crc = c.u32();
      CHECK(f.data_crc == crc32_bitwise(f.bytes.data(), all[i].offset));
    }
  }
  REQUIRE(!data);
  if (f.summary_start != 0) {
    REQUIRE(!f.summary.empty());
    CHECK(f.summary.front().offset == f.summary_start);
    const uint64_t crc_end = footer.offset + 9 + 16;
    CHECK(f.summary_crc == crc32_bitwise(f.bytes.data() + f.summary_start, crc_end - f.summary_start));
  }
  for (const Record& r : f.summary) {
    Cursor c = r.cursor();
    if (r.opcode == 0x03) {
      const uint16_t id = c.u16();
      std::string name = c.str();
      f.schemas[id] = {name, c.str()};
    } else if (r.opcode == 0x04) {
      const uint16_t id = c.u16();
      f.channel_schema[id] = c.u16();
      f.topics[id] = c.str();
      c.str();
      f.channel_metadata[id] = parse_string_map(c);
    }
  }
  for (const Record& r : f.data) {
    if (r.opcode != 0x06) continue;
    const Chunk k = parse_chunk(r);
    for (const Record& inner : parse_records(k.records.data(), k.records.size(), 0))
      if (inner.opcode == 0x05) f.messages.push_back(parse_message(inner));
  }
  return f;
}

// The record of `records` at file offset `offset`, or nullptr.
inline const Record* at_offset(const std::vector<Record>& records, uint64_t offset) {
  for (const Record& r : records)
    if (r.offset == offset) return &r;
  return nullptr;
}

}  // namespace mcap_test
