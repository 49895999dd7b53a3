#pragma once
/// @file
/// A structural check of a libtorch archive (a checkpoint or a training
/// state) before libtorch reads it. libtorch trusts the lengths inside the
/// archive: a corrupt `data.pkl` whose string length says 4 GB, or whose
/// memo index says 500 million, makes its unpickler allocate and fill
/// gigabytes before it fails (fuzz/targets/fuzz_checkpoint.cpp found both;
/// docs/reliability.md, "Fuzzing"). This check reads the whole file once
/// (checkpoints are megabytes) and refuses, with the entry and byte:
///
/// - a zip whose end record, central directory or local headers are
///   inconsistent or point outside the file, a compression other than
///   stored or deflate, an entry name with `..`, a zip64 archive;
/// - an entry whose CRC-32 does not match its bytes (a bit flip anywhere);
/// - in every `*.pkl` entry (the pickles libtorch unpickles): an unknown
///   opcode, a length-prefixed argument longer than what remains of the
///   entry, a memo index beyond the opcodes read so far (a pickler numbers
///   them as it goes) or a get of an index never put, a pickle without STOP;
/// - a TorchScript source (`code/*.py`) nested deeper than 200 brackets.
///
/// Nothing of libtorch is used: this runs in any build.

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

namespace amflow::policy {

struct ArchiveEntry {
  std::string name;
  std::uint64_t offset = 0;  ///< of its data in the file
  std::uint64_t size = 0;    ///< its bytes (uncompressed)
  std::uint64_t stored = 0;  ///< its bytes in the file (= size unless deflated)
  std::uint32_t crc = 0;     ///< CRC-32 of its (uncompressed) bytes
  bool deflated = false;
};

/// Checks the archive in `bytes` (the whole file). Returns its entries.
/// @throws std::runtime_error "<what>: <entry>: <why>" (what = e.g. the path).
std::vector<ArchiveEntry> check_torch_archive(const std::string& what,
                                              const std::vector<unsigned char>& bytes);
/// Reads `path` (at most `max_bytes`) and checks it; errors start with
/// `what` (default: the quoted path).
/// @throws std::runtime_error
std::vector<ArchiveEntry> check_torch_archive_file(const std::string& path,
                                                   const std::string& what = "",
                                                   std::uint64_t max_bytes = 4ull << 30);

/// Checks one pickle (protocol 0-5 opcodes). @throws std::runtime_error
/// "byte N: why".
void check_pickle(const unsigned char* data, std::size_t size);

}  // namespace amflow::policy
