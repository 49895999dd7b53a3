// The records of a ROS bag 2.0 read in file order (bag_scan.hpp). Written
// from the format's description (http://wiki.ros.org/Bags/Format/2.0), not
// from rosbag's code: a record is <u32 header_len><header><u32 data_len>
// <data>, a header a run of <u32 len><name>=<value> fields, integers little-
// endian. The file: "#ROSBAG V2.0\n", the file header record (op 0x03,
// padded to 4096 bytes), then per chunk a chunk record (op 0x05, holding
// connection (0x07) and message (0x02) records, maybe compressed) and its
// index data records (0x04), then at index_pos the index: connection records
// and chunk info records (0x06).

#include "bag_scan.hpp"

#include <bzlib.h>
#include <roslz4/lz4s.h>

#include <algorithm>
#include <cstring>
#include <filesystem>
#include <stdexcept>
#include <utility>

namespace amflow::ros_bridge::bag_scan {
namespace {

constexpr char kMagic[] = "#ROSBAG V2.0\n";
constexpr std::uint64_t kMagicSize = sizeof kMagic - 1;
constexpr int kOpMessage = 0x02, kOpFileHeader = 0x03, kOpIndexData = 0x04, kOpChunk = 0x05,
              kOpChunkInfo = 0x06, kOpConnection = 0x07;
constexpr std::uint64_t kCachedChunks = 4;

std::uint32_t le32(const std::uint8_t* p) {
  return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8 | std::uint32_t(p[2]) << 16 |
         std::uint32_t(p[3]) << 24;
}

// Bytes of a file, or of a chunk in memory, by offset.
class FileBytes {
 public:
  explicit FileBytes(std::ifstream& f) : f_(f) {}
  bool read(std::uint64_t pos, std::uint64_t n, std::uint8_t* out) const {
    f_.clear();
    f_.seekg(static_cast<std::streamoff>(pos));
    f_.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n));
    return static_cast<std::uint64_t>(f_.gcount()) == n;
  }

 private:
  std::ifstream& f_;
};

class MemoryBytes {
 public:
  explicit MemoryBytes(const std::vector<std::uint8_t>& b) : b_(b) {}
  bool read(std::uint64_t pos, std::uint64_t n, std::uint8_t* out) const {
    if (pos > b_.size() || n > b_.size() - pos) return false;
    std::memcpy(out, b_.data() + pos, n);
    return true;
  }

 private:
  const std::vector<std::uint8_t>& b_;
};

using Fields = std::map<std::string, std::string>;

// Parses a header's fields; false if they do not tile it.
bool parse_fields(const std::uint8_t* p, std::uint32_t n, Fields* out) {
  std::uint32_t off = 0;
  while (off < n) {
    if (n - off < 4) return false;
    const std::uint32_t len = le32(p + off);
    off += 4;
    if (len > n - off) return false;
    const auto* f = reinterpret_cast<const char*>(p + off);
    const auto* eq = static_cast<const char*>(std::memchr(f, '=', len));
    if (!eq) return false;
    (*out)[std::string(f, eq)] = std::string(eq + 1, f + len);
    off += len;
  }
  return true;
}

// A record's header and where its data lies, as far as the bytes before
// `end` hold it.
struct Record {
  enum class State { kWhole, kCutInHeader, kCutBeforeData, kCutInData } state = State::kWhole;
  Fields fields;
  std::uint64_t data_pos = 0;
  std::uint32_t data_len = 0;  // only from kCutInData on
  std::uint64_t data_end() const { return data_pos + data_len; }
};

template <class Bytes>
Record read_record(const Bytes& bytes, std::uint64_t pos, std::uint64_t end, bool* malformed) {
  Record r;
  *malformed = false;
  std::uint8_t len[4];
  if (end - pos < 4 || !bytes.read(pos, 4, len)) {
    r.state = Record::State::kCutInHeader;
    return r;
  }
  const std::uint32_t header_len = le32(len);
  if (header_len > end - pos - 4) {
    r.state = Record::State::kCutInHeader;
    return r;
  }
  std::vector<std::uint8_t> header(header_len);
  if (!bytes.read(pos + 4, header_len, header.data())) {
    r.state = Record::State::kCutInHeader;
    return r;
  }
  if (!parse_fields(header.data(), header_len, &r.fields)) *malformed = true;
  const std::uint64_t data_len_pos = pos + 4 + header_len;
  r.data_pos = data_len_pos + 4;
  if (end - data_len_pos < 4 || !bytes.read(data_len_pos, 4, len)) {
    r.state = Record::State::kCutBeforeData;
    return r;
  }
  r.data_len = le32(len);
  if (r.data_len > end - r.data_pos) r.state = Record::State::kCutInData;
  return r;
}

std::string at(std::uint64_t pos) { return "at byte " + std::to_string(pos); }

const std::string& field(const Fields& f, const char* name, const std::string& where) {
  const auto it = f.find(name);
  if (it == f.end()) throw std::runtime_error(where + ": no '" + name + "' field");
  return it->second;
}

std::uint64_t int_field(const Fields& f, const char* name, std::size_t bytes,
                        const std::string& where) {
  const std::string& v = field(f, name, where);
  if (v.size() != bytes)
    throw std::runtime_error(where + ": field '" + name + "' has " + std::to_string(v.size()) +
                             " bytes, not " + std::to_string(bytes));
  std::uint64_t x = 0;
  for (std::size_t i = bytes; i-- > 0;) x = x << 8 | static_cast<std::uint8_t>(v[i]);
  return x;
}

int op_of(const Record& r, const std::string& where) {
  return static_cast<int>(int_field(r.fields, "op", 1, where));
}

// Reads the records of a decompressed whole chunk into `s`.
void read_chunk(const std::vector<std::uint8_t>& data, std::uint32_t index, Scan* s) {
  const Chunk& c = s->chunks[index];
  const MemoryBytes bytes(data);
  std::uint64_t off = 0;
  while (off < data.size()) {
    const std::string where = "the chunk " + at(c.pos) + ", its record at offset " +
                              std::to_string(off) + " of " + std::to_string(data.size());
    bool malformed = false;
    const Record r = read_record(bytes, off, data.size(), &malformed);
    if (r.state != Record::State::kWhole)
      throw std::runtime_error(where + ": the record runs past the chunk's end");
    if (malformed) throw std::runtime_error(where + ": its header's fields do not parse");
    const int op = op_of(r, where);
    if (op == kOpConnection) {
      Fields conn;
      if (!parse_fields(data.data() + r.data_pos, r.data_len, &conn))
        throw std::runtime_error(where + ": the connection's fields do not parse");
      const auto id = static_cast<std::uint32_t>(int_field(r.fields, "conn", 4, where));
      s->connections.emplace(id,
                             Connection{field(r.fields, "topic", where), field(conn, "type", where),
                                        field(conn, "md5sum", where)});
    } else if (op == kOpMessage) {
      MessageRef m;
      m.conn = static_cast<std::uint32_t>(int_field(r.fields, "conn", 4, where));
      if (!s->connections.count(m.conn))
        throw std::runtime_error(where + ": a message of connection " + std::to_string(m.conn) +
                                 ", which no connection record before it defines");
      const std::uint64_t t = int_field(r.fields, "time", 8, where);
      m.sec = static_cast<std::uint32_t>(t & 0xffffffffu);
      m.nsec = static_cast<std::uint32_t>(t >> 32);
      m.chunk = index;
      m.offset = static_cast<std::uint32_t>(r.data_pos);
      m.size = r.data_len;
      s->messages.push_back(m);
    } else {
      throw std::runtime_error(where + ": op " + std::to_string(op) +
                               ", not a connection (7) or message (2) record");
    }
    off = r.data_end();
  }
}

// The whole message records of a chunk's bytes that the file cut off.
std::uint64_t count_messages(const std::vector<std::uint8_t>& data) {
  const MemoryBytes bytes(data);
  std::uint64_t n = 0, off = 0;
  while (off < data.size()) {
    bool malformed = false;
    const Record r = read_record(bytes, off, data.size(), &malformed);
    if (r.state != Record::State::kWhole || malformed) break;
    const auto op = r.fields.find("op");
    if (op != r.fields.end() && op->second.size() == 1 && op->second[0] == kOpMessage) ++n;
    off = r.data_end();
  }
  return n;
}

// The index from header.index_pos: conn_count connection records and
// chunk_count chunk info records, up to the end of the file.
bool index_whole(const FileBytes& bytes, const FileHeader& h) {
  std::uint64_t pos = h.index_pos, n = 0;
  while (pos < h.file_size) {
    bool malformed = false;
    const Record r = read_record(bytes, pos, h.file_size, &malformed);
    if (r.state != Record::State::kWhole || malformed) return false;
    const auto op = r.fields.find("op");
    if (op == r.fields.end() || op->second.size() != 1 ||
        (op->second[0] != kOpConnection && op->second[0] != kOpChunkInfo))
      return false;
    ++n;
    pos = r.data_end();
  }
  return n == std::uint64_t(h.conn_count) + h.chunk_count;
}

// Describes the chunk at `pos` that the file ends inside; counts its
// whole messages when they are not compressed.
void describe_cut_chunk(const FileBytes& bytes, std::uint64_t pos, std::uint64_t end,
                        const Record& r, Scan* s) {
  s->lost_from = pos;
  const auto c = r.fields.find("compression");
  const std::string compression = c == r.fields.end() ? "none" : c->second;
  std::uint64_t have = 0;
  if (r.state == Record::State::kCutBeforeData) {
    s->lost_what = "a chunk cut off before its data";
  } else if (r.data_len == 0) {
    // A writer writes a chunk's sizes when it closes it: 0 is an open one.
    have = end - r.data_pos;
    s->lost_what =
        "an unfinished chunk (its writer never closed it), " + std::to_string(have) + " bytes";
  } else {
    have = end - r.data_pos;
    s->lost_what = "a chunk cut off after " + std::to_string(have) + " of its " +
                   std::to_string(r.data_len) + " bytes";
  }
  if (compression != "none") {
    s->lost_messages_counted = have == 0;
    s->lost_what += " (" + compression + "-compressed)";
    return;
  }
  std::vector<std::uint8_t> data(have);
  if (have > 0 && !bytes.read(r.data_pos, have, data.data())) return;
  s->lost_messages = count_messages(data);
}

}  // namespace

FileHeader read_file_header(const std::string& path) {
  FileHeader h;
  std::error_code ec;
  h.file_size = std::filesystem::file_size(path, ec);
  if (ec) throw std::runtime_error("cannot read its size: " + ec.message());
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open it");
  const FileBytes bytes(f);
  const std::uint64_t n = std::min(h.file_size, kMagicSize);
  std::vector<std::uint8_t> start(n);
  if (n == 0 || !bytes.read(0, n, start.data()) || std::memcmp(start.data(), kMagic, n) != 0)
    return h;
  h.is_v2 = true;
  if (h.file_size < kMagicSize) {
    h.cut = "is cut off inside its version line, after " + std::to_string(h.file_size) +
            " of its " + std::to_string(kMagicSize) + " bytes";
    return h;
  }
  bool malformed = false;
  const Record r = read_record(bytes, kMagicSize, h.file_size, &malformed);
  const std::string where = "its file header record " + at(kMagicSize);
  if (r.state != Record::State::kWhole) {
    // rosbag pads the record to 4096 bytes of header and data: it ends at 4117.
    const std::string end = r.state == Record::State::kCutInData ? std::to_string(r.data_end())
                                                                 : "4117 in bags rosbag writes";
    h.cut = "is cut off inside its file header: the file has " + std::to_string(h.file_size) +
            " bytes, the header record ends at byte " + end + "; no chunk is left to read";
    return h;
  }
  try {
    if (malformed || op_of(r, where) != kOpFileHeader) throw std::runtime_error("not a header");
    h.index_pos = int_field(r.fields, "index_pos", 8, where);
    h.conn_count = static_cast<std::uint32_t>(int_field(r.fields, "conn_count", 4, where));
    h.chunk_count = static_cast<std::uint32_t>(int_field(r.fields, "chunk_count", 4, where));
  } catch (const std::runtime_error&) {
    h.is_v2 = false;  // not a bag 2.0 this reader understands: rosbag says why
    return h;
  }
  h.encrypted = r.fields.count("encryptor") > 0 && !r.fields.at("encryptor").empty();
  h.end = r.data_end();
  h.whole = true;
  return h;
}

Scan scan(const std::string& path, const FileHeader& header) {
  Scan s;
  s.header = header;
  const std::uint64_t size = header.file_size;
  s.lost_from = size;
  if (header.encrypted)
    throw std::runtime_error(
        "it is encrypted (its file header names an encryptor): its chunks "
        "cannot be read without its index");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw std::runtime_error("cannot open it");
  const FileBytes bytes(f);
  const bool index_inside = header.index_pos != 0 && header.index_pos < size;
  const std::uint64_t stop = index_inside ? header.index_pos : size;
  std::uint64_t pos = header.end;
  while (pos < stop) {
    const std::string where = "the record " + at(pos);
    bool malformed = false;
    const Record r = read_record(bytes, pos, stop, &malformed);
    if (r.state == Record::State::kCutInHeader) {
      s.lost_from = pos;
      s.lost_what = "a record cut off inside its header";
      s.cut_after_chunk = true;
      break;
    }
    if (malformed) throw std::runtime_error(where + ": its header's fields do not parse");
    const int op = op_of(r, where);
    if (op == kOpChunk) {
      if (r.state != Record::State::kWhole || r.data_len == 0) {
        describe_cut_chunk(bytes, pos, stop, r, &s);
        break;
      }
      Chunk c;
      c.pos = pos;
      c.data_pos = r.data_pos;
      c.data_size = r.data_len;
      c.size = static_cast<std::uint32_t>(int_field(r.fields, "size", 4, where));
      c.compression = field(r.fields, "compression", where);
      std::vector<std::uint8_t> data(c.data_size);
      if (!bytes.read(c.data_pos, c.data_size, data.data()))
        throw std::runtime_error(where + ": cannot read its " + std::to_string(c.data_size) +
                                 " bytes");
      s.chunks.push_back(c);
      try {
        data = decompress(c.compression, std::move(data), c.size);
      } catch (const std::exception& e) {
        throw std::runtime_error("the chunk " + at(pos) + ": " + e.what());
      }
      read_chunk(data, static_cast<std::uint32_t>(s.chunks.size() - 1), &s);
    } else if (op == kOpIndexData) {
      if (r.state != Record::State::kWhole) {
        s.lost_from = pos;
        s.lost_what = "the index data records of the last chunk";
        s.cut_after_chunk = true;
        break;
      }
    } else if (op == kOpConnection || op == kOpChunkInfo) {
      // An index the file header does not point to: its writer stopped
      // between writing the index and the header.
      s.lost_from = pos;
      s.lost_what = "an index its file header does not point to";
      s.cut_after_chunk = true;
      break;
    } else {
      throw std::runtime_error(where + ": op " + std::to_string(op) +
                               ", not a chunk (5) or index data (4) record");
    }
    pos = r.data_end();
  }
  if (!index_inside) {
    s.index_missing = true;
  } else if (s.lost_from == size && !index_whole(bytes, header)) {
    s.index_missing = true;
    s.lost_from = header.index_pos;
    s.lost_what = "the index";
    s.cut_after_chunk = true;
  }
  return s;
}

std::vector<std::uint8_t> decompress(const std::string& compression, std::vector<std::uint8_t> in,
                                     std::uint32_t size) {
  const std::string what = compression + " data of " + std::to_string(in.size()) + " bytes";
  if (compression == "none") {
    if (in.size() != size)
      throw std::runtime_error(what + ", not the " + std::to_string(size) + " its header says");
    return in;
  }
  std::vector<std::uint8_t> out(size);
  unsigned out_size = size;
  if (compression == "bz2") {
    const int rc = BZ2_bzBuffToBuffDecompress(reinterpret_cast<char*>(out.data()), &out_size,
                                              reinterpret_cast<char*>(in.data()),
                                              static_cast<unsigned>(in.size()), 0, 0);
    if (rc != BZ_OK)
      throw std::runtime_error(what + " do not decompress (bzip2 error " + std::to_string(rc) +
                               ")");
  } else if (compression == "lz4") {
    const int rc = roslz4_buffToBuffDecompress(reinterpret_cast<char*>(in.data()),
                                               static_cast<unsigned>(in.size()),
                                               reinterpret_cast<char*>(out.data()), &out_size);
    if (rc != ROSLZ4_OK)
      throw std::runtime_error(what + " do not decompress (roslz4 error " + std::to_string(rc) +
                               ")");
  } else {
    throw std::runtime_error("compression '" + compression + "', not one of: none, bz2, lz4");
  }
  if (out_size != size)
    throw std::runtime_error(what + " decompress to " + std::to_string(out_size) +
                             " bytes, not the " + std::to_string(size) + " its header says");
  return out;
}

ChunkReader::ChunkReader(const std::string& path, const std::vector<Chunk>& chunks)
    : file_(path, std::ios::binary), chunks_(chunks) {
  if (!file_) throw std::runtime_error("cannot open it again");
}

const std::vector<std::uint8_t>& ChunkReader::chunk(std::uint32_t index) {
  for (auto it = cache_.begin(); it != cache_.end(); ++it)
    if (it->first == index) {
      cache_.splice(cache_.begin(), cache_, it);
      return cache_.front().second;
    }
  const Chunk& c = chunks_.at(index);
  std::vector<std::uint8_t> data(c.data_size);
  if (!FileBytes(file_).read(c.data_pos, c.data_size, data.data()))
    throw std::runtime_error("the chunk " + at(c.pos) + " cannot be read again");
  cache_.emplace_front(index, decompress(c.compression, std::move(data), c.size));
  if (cache_.size() > kCachedChunks) cache_.pop_back();
  return cache_.front().second;
}

const std::uint8_t* ChunkReader::data(const MessageRef& m) {
  const Chunk& c = chunks_.at(m.chunk);
  if (c.compression != "none") return chunk(m.chunk).data() + m.offset;
  buffer_.resize(std::max<std::size_t>(m.size, 1));
  if (!FileBytes(file_).read(c.data_pos + m.offset, m.size, buffer_.data()))
    throw std::runtime_error("the message at byte " + std::to_string(c.data_pos + m.offset) +
                             " cannot be read again");
  return buffer_.data();
}

}  // namespace amflow::ros_bridge::bag_scan
