// McapWriter against an independent reader (tests/mcap_support.hpp): record
// framing, CRCs, summary offsets, chunk and message indexes, zstd chunks,
// deterministic bytes, errors.
#include <doctest/doctest.h>

#include <fstream>

#include "sensorcl/engine/base/error.hpp"
#include "sensorcl/engine/base/mcap_writer.hpp"
#include "tests/mcap_support.hpp"
#include "tests/support.hpp"

using namespace sensorcl;
namespace fs = std::filesystem;

namespace {

std::vector<uint8_t> payload(size_t n, uint8_t seed) {
  std::vector<uint8_t> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = static_cast<uint8_t>(seed + 7 * i);
  return v;
}

// Two channels on one schema, 40 messages of 100..139 bytes, times out of order at the end.
void write_sample(const fs::path& path, McapWriterOptions options) {
  McapWriter w(path, options);
  const uint16_t s = w.add_schema("test/msg/Blob", "ros2msg", "uint8[] data");
  const uint16_t a = w.add_channel(s, "/a", "cdr", {{"offered_qos_profiles", ""}, {"k", "v"}});
  const uint16_t b = w.add_channel(s, "/b", "cdr");
  for (uint32_t i = 0; i < 40; ++i)
    w.write(i % 3 ? a : b, i, 1000 * i + 5, 1000 * i + 6, payload(100 + i, static_cast<uint8_t>(i)));
  w.write(a, 99, 3, 3, payload(10, 1));  // earlier than everything
  w.close();
}

std::vector<uint8_t> slurp(const fs::path& p) {
  std::ifstream in(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(in), {}};
}

}  // namespace

TEST_CASE("mcap writer: records, CRCs, summary offsets and indexes read back independently") {
  test::TempDir dir("mcap");
  for (const uint64_t chunk_bytes : {uint64_t(1) << 20, uint64_t(700)}) {
    CAPTURE(chunk_bytes);
    const fs::path path = dir / "sample.mcap";
    write_sample(path, {.chunk_bytes = chunk_bytes});
    const mcap_test::File f = mcap_test::read(path);
    CHECK(f.profile == "ros2");
    CHECK(f.library.rfind("sensorcl ", 0) == 0);

    // Every message, in call order, with its channel and times.
    REQUIRE(f.messages.size() == 41);
    for (uint32_t i = 0; i < 40; ++i) {
      CHECK(f.messages[i].channel == (i % 3 ? 0 : 1));
      CHECK(f.messages[i].sequence == i);
      CHECK(f.messages[i].log_time == 1000 * i + 5);
      CHECK(f.messages[i].publish_time == 1000 * i + 6);
      CHECK(f.messages[i].data == payload(100 + i, static_cast<uint8_t>(i)));
    }
    CHECK(f.topics == std::map<uint16_t, std::string>{{0, "/a"}, {1, "/b"}});
    CHECK(f.channel_schema.at(0) == 1);
    CHECK(f.schemas.at(1) == std::pair<std::string, std::string>{"test/msg/Blob", "ros2msg"});
    CHECK(f.channel_metadata.at(0) == std::map<std::string, std::string>{{"offered_qos_profiles", ""}, {"k", "v"}});

    // Chunks: each followed by one Message Index per channel it holds,
    // whose entries land on Message records of that channel and time.
    size_t chunks = 0;
    std::vector<std::pair<uint64_t, uint64_t>> chunk_spans;  // offset, length
    for (size_t i = 0; i < f.data.size(); ++i) {
      if (f.data[i].opcode != 0x06) continue;
      ++chunks;
      chunk_spans.push_back({f.data[i].offset, f.data[i].length});
      const mcap_test::Chunk k = mcap_test::parse_chunk(f.data[i]);
      const auto records = mcap_test::parse_records(k.records.data(), k.records.size(), 0);
      std::map<uint16_t, size_t> in_chunk;
      uint64_t lo = UINT64_MAX, hi = 0;
      for (const auto& r : records)
        if (r.opcode == 0x05) {
          const auto m = mcap_test::parse_message(r);
          ++in_chunk[m.channel];
          lo = std::min(lo, m.log_time), hi = std::max(hi, m.log_time);
        }
      CHECK(k.start_time == lo);
      CHECK(k.end_time == hi);
      size_t j = i + 1;
      for (; j < f.data.size() && f.data[j].opcode == 0x07; ++j) {
        mcap_test::Cursor c = f.data[j].cursor();
        const uint16_t channel = c.u16();
        const uint32_t bytes = c.u32();
        CHECK(bytes % 16 == 0);
        CHECK(bytes / 16 == in_chunk[channel]);
        for (uint32_t e = 0; e < bytes / 16; ++e) {
          const uint64_t time = c.u64(), offset = c.u64();
          const mcap_test::Record* r = mcap_test::at_offset(records, offset);
          REQUIRE(r != nullptr);
          const auto m = mcap_test::parse_message(*r);
          CHECK(m.channel == channel);
          CHECK(m.log_time == time);
        }
        CHECK(c.done());
        in_chunk.erase(channel);
      }
      CHECK(in_chunk.empty());
    }
    if (chunk_bytes == 700) CHECK(chunks > 3);
    else CHECK(chunks == 1);

    // Summary: groups by opcode, Summary Offsets pointing at them.
    std::map<uint8_t, std::pair<uint64_t, uint64_t>> groups;  // opcode -> start, length
    for (const auto& r : f.summary) {
      if (r.opcode == 0x0E) continue;
      auto& g = groups[r.opcode];
      if (g.second == 0) g.first = r.offset;
      CHECK(g.first + g.second == r.offset);  // contiguous: grouped
      g.second += r.length;
    }
    CHECK(groups.size() == 4);  // Schema, Channel, Statistics, Chunk Index
    size_t offsets = 0;
    for (const auto& r : f.summary) {
      if (r.opcode != 0x0E) continue;
      if (offsets++ == 0) CHECK(r.offset == f.summary_offset_start);
      mcap_test::Cursor c = r.cursor();
      const uint8_t op = c.u8();
      const uint64_t start = c.u64(), length = c.u64();
      REQUIRE(groups.count(op));
      CHECK(groups[op] == std::pair<uint64_t, uint64_t>{start, length});
      const mcap_test::Record* first = mcap_test::at_offset(f.summary, start);
      REQUIRE(first);
      CHECK(first->opcode == op);
    }
    CHECK(offsets == groups.size());

    // Chunk Indexes: offsets, lengths, message index offsets and sizes.
    size_t index_no = 0;
    for (const auto& r : f.summary) {
      if (r.opcode != 0x08) continue;
      REQUIRE(index_no < chunk_spans.size());
      mcap_test::Cursor c = r.cursor();
      c.u64(), c.u64();
      const uint64_t offset = c.u64(), length = c.u64();
      CHECK(offset == chunk_spans[index_no].first);
      CHECK(length == chunk_spans[index_no].second);
      const mcap_test::Record* chunk = mcap_test::at_offset(f.data, offset);
      REQUIRE(chunk);
      CHECK(chunk->opcode == 0x06);
      const uint32_t map_bytes = c.u32();
      uint64_t index_total = 0;
      for (uint32_t e = 0; e < map_bytes / 10; ++e) {
        const uint16_t channel = c.u16();
        const uint64_t at = c.u64();
        const mcap_test::Record* mi = mcap_test::at_offset(f.data, at);
        REQUIRE(mi);
        CHECK(mi->opcode == 0x07);
        CHECK(mi->cursor().u16() == channel);
        index_total += mi->length;
      }
      CHECK(c.u64() == index_total);
      CHECK(c.str() == "");
      const mcap_test::Chunk k = mcap_test::parse_chunk(*chunk);
      const uint64_t compressed = c.u64(), uncompressed = c.u64();
      CHECK(uncompressed == k.uncompressed_size);
      CHECK(compressed == k.uncompressed_size);
      CHECK(c.done());
      ++index_no;
    }
    CHECK(index_no == chunks);

    // Statistics.
    for (const auto& r : f.summary) {
      if (r.opcode != 0x0B) continue;
      mcap_test::Cursor c = r.cursor();
      CHECK(c.u64() == 41);
      CHECK(c.u16() == 1);
      CHECK(c.u32() == 2);
      CHECK(c.u32() == 0);
      CHECK(c.u32() == 0);
      CHECK(c.u32() == chunks);
      CHECK(c.u64() == 3);
      CHECK(c.u64() == 39005);
      CHECK(c.u32() == 20);
      CHECK(c.u16() == 0);
      CHECK(c.u64() == 27);  // i % 3 != 0 for 26 of i < 40, and the last one
      CHECK(c.u16() == 1);
      CHECK(c.u64() == 14);
      CHECK(c.done());
    }
  }
}

TEST_CASE("mcap writer: statistics accessor counts messages per channel") {
  test::TempDir dir("mcap");
  McapWriter w(dir / "s.mcap");
  const uint16_t s = w.add_schema("x", "ros2msg", "");
  const uint16_t a = w.add_channel(s, "/a", "cdr"), b = w.add_channel(0, "/b", "cdr");
  for (int i = 0; i < 5; ++i) w.write(a, 0, 10, 10, payload(3, 0));
  w.write(b, 0, 7, 7, payload(3, 0));
  CHECK(w.message_count(a) == 5);
  CHECK(w.message_count(b) == 1);
  CHECK(w.message_count(9) == 0);
  CHECK(w.statistics().message_count == 6);
  CHECK(w.statistics().message_start_time == 7);
  CHECK(w.statistics().message_end_time == 10);
  w.close();
  CHECK(!w.is_open());
  CHECK(w.statistics().chunk_count == 1);
}

TEST_CASE("mcap writer: zstd chunks decompress to the uncompressed file's records") {
  test::TempDir dir("mcap");
  write_sample(dir / "plain.mcap", {.chunk_bytes = 900});
  write_sample(dir / "zstd.mcap", {.compression = "zstd", .chunk_bytes = 900});
  const mcap_test::File plain = mcap_test::read(dir / "plain.mcap");
  const mcap_test::File packed = mcap_test::read(dir / "zstd.mcap");
  std::vector<std::vector<uint8_t>> a, b;
  for (const auto& r : plain.data)
    if (r.opcode == 0x06) a.push_back(mcap_test::parse_chunk(r).records);
  for (const auto& r : packed.data)
    if (r.opcode == 0x06) {
      const auto k = mcap_test::parse_chunk(r);
      CHECK(k.compression == "zstd");
      b.push_back(k.records);
    }
  CHECK(a.size() > 1);
  CHECK(a == b);
  CHECK(packed.bytes.size() < plain.bytes.size());
  // The Chunk Indexes name the compression and the compressed size.
  for (const auto& r : packed.summary)
    if (r.opcode == 0x08) {
      mcap_test::Cursor c = r.cursor();
      c.u64(), c.u64();
      const uint64_t offset = c.u64();
      c.u64();
      c.at += c.u32();
      c.u64();
      CHECK(c.str() == "zstd");
      const uint64_t compressed = c.u64();
      mcap_test::Cursor chunk = mcap_test::at_offset(packed.data, offset)->cursor();
      chunk.u64(), chunk.u64(), chunk.u64(), chunk.u32(), chunk.str();
      CHECK(chunk.u64() == compressed);
    }
}

TEST_CASE("mcap writer: the same calls give the same bytes") {
  test::TempDir dir("mcap");
  for (const char* compression : {"", "zstd"}) {
    write_sample(dir / "1.mcap", {.compression = compression, .chunk_bytes = 800});
    write_sample(dir / "2.mcap", {.compression = compression, .chunk_bytes = 800});
    CHECK(slurp(dir / "1.mcap") == slurp(dir / "2.mcap"));
  }
}

TEST_CASE("mcap writer: an empty file is valid and has a summary") {
  test::TempDir dir("mcap");
  { McapWriter w(dir / "e.mcap", {.profile = ""}); }  // the destructor closes
  const mcap_test::File f = mcap_test::read(dir / "e.mcap");
  CHECK(f.profile == "");
  CHECK(f.messages.empty());
  CHECK(f.data.size() == 1);  // DataEnd only
}

TEST_CASE("mcap writer: errors name the file") {
  test::TempDir dir("mcap");
  const fs::path path = dir / "x.mcap";
  auto where_is_path = [&](auto&& call) {
    try {
      call();
      FAIL("no error");
    } catch (const Error& e) {
      CHECK(e.where() == path.string());
    }
  };
  where_is_path([&] { McapWriter(path, {.compression = "lz5"}); });
  where_is_path([&] { McapWriter(path, {.chunk_bytes = 0}); });
  {
    McapWriter w(path);
    where_is_path([&] { w.add_channel(3, "/t", "cdr"); });
    where_is_path([&] { w.write(0, 0, 0, 0, {}); });
    w.close();
    w.close();  // a second close does nothing
    where_is_path([&] { w.write(0, 0, 0, 0, {}); });
    where_is_path([&] { w.add_schema("a", "b", "c"); });
    where_is_path([&] { w.add_channel(0, "/t", "cdr"); });
  }
  const fs::path bad = dir / "missing" / "x.mcap";
  try {
    McapWriter w(bad);
    FAIL("no error");
  } catch (const Error& e) {
    CHECK(e.where() == bad.string());
  }
}
