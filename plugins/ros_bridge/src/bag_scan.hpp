#pragma once
// A ROS bag 2.0 file read record by record from its start, as `rosbag
// reindex` reads it, for the bags whose index rosbag cannot read: one cut
// off mid-recording (a robot that lost power, a copy that stopped) or whose
// writer never closed it. The whole chunks are kept; what follows the last
// of them is described. The format: http://wiki.ros.org/Bags/Format/2.0
// (records of a length-prefixed header of `name=value` fields and a
// length-prefixed data part; little-endian). C++17 with no ROS header:
// bag.cpp turns the records into ROS messages. Private to ros_bridge.

#include <cstdint>
#include <fstream>
#include <list>
#include <map>
#include <string>
#include <vector>

namespace amflow::ros_bridge::bag_scan {

/// The file header record of a bag 2.0 (what follows "#ROSBAG V2.0\n").
struct FileHeader {
  bool is_v2 = false;  ///< the file starts with "#ROSBAG V2.0\n" (or is cut inside it)
  bool whole = false;  ///< the header record is whole (else `cut` says where it ends)
  std::string cut;     ///< why it is not whole, located (only when is_v2 && !whole)
  std::uint64_t file_size = 0;
  std::uint64_t end = 0;        ///< the byte after the header record: the first chunk's
  std::uint64_t index_pos = 0;  ///< where the index starts; 0: never written
  std::uint32_t conn_count = 0, chunk_count = 0;
  bool encrypted = false;  ///< an `encryptor` field: chunks this reader cannot decrypt
};

/// Reads the file header of `path`. @throws std::runtime_error if the file
/// cannot be read (the message names no path: the caller's does).
FileHeader read_file_header(const std::string& path);

/// A connection record: a topic and the type of its messages.
struct Connection {
  std::string topic, type, md5sum;
};

/// A message record of a whole chunk: where its serialized data lies.
struct MessageRef {
  std::uint32_t conn = 0;
  std::uint32_t sec = 0, nsec = 0;  ///< record time
  std::uint32_t chunk = 0;          ///< index in Scan::chunks
  std::uint32_t offset = 0;         ///< of the data in the uncompressed chunk
  std::uint32_t size = 0;           ///< bytes of data
};

/// A whole chunk record.
struct Chunk {
  std::uint64_t pos = 0;        ///< of the record in the file
  std::uint64_t data_pos = 0;   ///< of its (compressed) data in the file
  std::uint32_t data_size = 0;  ///< bytes of (compressed) data
  std::uint32_t size = 0;       ///< bytes uncompressed
  std::string compression;      ///< none, bz2 or lz4
};

/// What a sequential read of a bag found.
struct Scan {
  FileHeader header;
  std::vector<Chunk> chunks;  ///< the whole ones, in file order
  std::map<std::uint32_t, Connection> connections;
  std::vector<MessageRef> messages;  ///< of the whole chunks, in file order
  /// True when rosbag's failure is explained: the index was never written,
  /// lies past the end of the file, or is not whole. False: the index is
  /// whole and the bag is damaged otherwise (nothing here applies).
  bool index_missing = false;
  /// The first byte that is not in a whole record (header.file_size: none).
  std::uint64_t lost_from = 0;
  /// What the bytes from lost_from are: "a chunk cut off after 40000 of its
  /// 786432 bytes", "an unfinished chunk", "the index", ...; empty if none.
  std::string lost_what;
  std::uint64_t lost_messages = 0;    ///< whole message records among them
  bool lost_messages_counted = true;  ///< false: in a compressed chunk, not counted
  bool cut_after_chunk = false;       ///< the lost bytes follow a whole chunk (not inside one)
};

/// Reads `path`'s records from `header.end` on. @throws std::runtime_error
/// (located: the byte offset and record) for a record that is whole but
/// malformed, an encrypted bag, or a compression other than none/bz2/lz4.
Scan scan(const std::string& path, const FileHeader& header);

/// The data of MessageRefs, reading (and decompressing) their chunks; keeps
/// the last few decompressed chunks. Not thread-safe.
class ChunkReader {
 public:
  ChunkReader(const std::string& path, const std::vector<Chunk>& chunks);
  /// The serialized message, valid until the next call. @throws
  /// std::runtime_error if the file changed under it.
  const std::uint8_t* data(const MessageRef& m);

 private:
  const std::vector<std::uint8_t>& chunk(std::uint32_t index);
  std::ifstream file_;
  const std::vector<Chunk>& chunks_;
  std::vector<std::uint8_t> buffer_;
  std::list<std::pair<std::uint32_t, std::vector<std::uint8_t>>> cache_;  // most recent first
};

/// Decompresses `in` (a chunk's data) into `size` bytes. @throws
/// std::runtime_error naming the compression and what failed.
std::vector<std::uint8_t> decompress(const std::string& compression, std::vector<std::uint8_t> in,
                                     std::uint32_t size);

}  // namespace amflow::ros_bridge::bag_scan
