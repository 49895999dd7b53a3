#include "amflow/policy/archive_check.hpp"

#include <zlib.h>

#include <fstream>
#include <stdexcept>
#include <string_view>

namespace amflow::policy {
namespace {

[[noreturn]] void fail(const std::string& what) { throw std::runtime_error(what); }

std::uint32_t u16(const unsigned char* p) { return std::uint32_t(p[0]) | std::uint32_t(p[1]) << 8; }
std::uint32_t u32(const unsigned char* p) { return u16(p) | u16(p + 2) << 16; }
std::uint64_t u64(const unsigned char* p) { return std::uint64_t(u32(p)) | std::uint64_t(u32(p + 4)) << 32; }

constexpr std::uint32_t kEndSig = 0x06054b50, kCentralSig = 0x02014b50, kLocalSig = 0x04034b50;

// Inflates a raw-deflate stream of `in` into exactly `out_size` bytes.
bool inflate_exact(const unsigned char* in, std::size_t in_size, std::vector<unsigned char>& out,
                   std::size_t out_size) {
  out.assign(out_size, 0);
  z_stream z{};
  if (inflateInit2(&z, -MAX_WBITS) != Z_OK) return false;
  z.next_in = const_cast<unsigned char*>(in);
  z.avail_in = static_cast<uInt>(in_size);
  z.next_out = out.data();
  z.avail_out = static_cast<uInt>(out_size);
  const int r = inflate(&z, Z_FINISH);
  const bool ok = r == Z_STREAM_END && z.total_out == out_size;
  inflateEnd(&z);
  return ok;
}

void check_brackets(const unsigned char* d, std::size_t n) {
  int depth = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const unsigned char c = d[i];
    if (c == '(' || c == '[' || c == '{') {
      if (++depth > 200)
        fail("byte " + std::to_string(i) + ": brackets nested deeper than 200 (TorchScript's "
             "parser recurses on each)");
    } else if (c == ')' || c == ']' || c == '}') {
      if (depth > 0) --depth;
    }
  }
}

}  // namespace

void check_pickle(const unsigned char* d, std::size_t n) {
  std::size_t i = 0, ops = 0;
  std::vector<bool> put;  // memo indices put so far
  auto at = [&](std::size_t pos) { return "byte " + std::to_string(pos) + ": "; };
  auto need = [&](std::size_t pos, std::uint64_t len, const char* op) {
    if (len > n - i)
      fail(at(pos) + op + " says " + std::to_string(len) + " bytes, " + std::to_string(n - i) +
           " remain");
  };
  auto line = [&](std::size_t pos, const char* op) {
    while (i < n && d[i] != '\n') ++i;
    if (i == n) fail(at(pos) + op + ": no end of line");
    ++i;
  };
  auto memo_put = [&](std::size_t pos, std::uint64_t id) {
    if (id > ops) fail(at(pos) + "memo index " + std::to_string(id) + " after only " +
                       std::to_string(ops) + " opcodes (a pickler numbers them as it goes)");
    if (put.size() <= id) put.resize(static_cast<std::size_t>(id) + 1, false);
    put[static_cast<std::size_t>(id)] = true;
  };
  auto memo_get = [&](std::size_t pos, std::uint64_t id) {
    if (id >= put.size() || !put[static_cast<std::size_t>(id)])
      fail(at(pos) + "memo index " + std::to_string(id) + " read but never put");
  };
  while (i < n) {
    const std::size_t pos = i;
    const unsigned char op = d[i++];
    ++ops;
    switch (op) {
      // No argument.
      case '(': case '.': case '0': case '1': case '2': case 'N': case 0x88: case 0x89:
      case 'R': case 'b': case 'd': case '}': case 'a': case 'e': case 'l': case ']':
      case 's': case 'u': case 't': case ')': case 0x85: case 0x86: case 0x87: case 'Q':
      case 0x81: case 0x92: case 0x93: case 0x8f: case 0x90: case 0x91: case 0x97:
      case 0x98: case 'o':
        if (op == '.') return;  // STOP
        break;
      case 0x94:  // MEMOIZE: the next index
        memo_put(pos, put.size());
        break;
      case 0x80:  // PROTO
        need(pos, 1, "PROTO");
        if (d[i] > 5) fail(at(pos) + "pickle protocol " + std::to_string(d[i]) + " (0 to 5 exist)");
        ++i;
        break;
      case 'K': case 0x82:  // BININT1, EXT1
        need(pos, 1, "a 1-byte argument");
        ++i;
        break;
      case 'h':  // BINGET
        need(pos, 1, "BINGET");
        memo_get(pos, d[i++]);
        break;
      case 'q':  // BINPUT
        need(pos, 1, "BINPUT");
        memo_put(pos, d[i++]);
        break;
      case 'M': case 0x83:  // BININT2, EXT2
        need(pos, 2, "a 2-byte argument");
        i += 2;
        break;
      case 'J': case 0x84:  // BININT, EXT4
        need(pos, 4, "a 4-byte argument");
        i += 4;
        break;
      case 'j':  // LONG_BINGET
        need(pos, 4, "LONG_BINGET");
        memo_get(pos, u32(d + i));
        i += 4;
        break;
      case 'r':  // LONG_BINPUT
        need(pos, 4, "LONG_BINPUT");
        memo_put(pos, u32(d + i));
        i += 4;
        break;
      case 'G':  // BINFLOAT
        need(pos, 8, "BINFLOAT");
        i += 8;
        break;
      case 0x95:  // FRAME: a length the frame's opcodes must fill
        need(pos, 8, "FRAME");
        i += 8;
        need(pos, u64(d + i - 8), "FRAME");
        break;
      case 'U': case 'C': case 0x8c: case 0x8a: {  // 1-byte lengths
        need(pos, 1, "a 1-byte length");
        const std::uint64_t len = d[i++];
        need(pos, len, "a short string or bytes");
        i += static_cast<std::size_t>(len);
        break;
      }
      case 'T': case 'B': case 'X': case 0x8b: {  // 4-byte lengths
        need(pos, 4, "a 4-byte length");
        const std::uint64_t len = u32(d + i);
        i += 4;
        if (op == 'T' && (len & 0x80000000u)) fail(at(pos) + "BINSTRING with a negative length");
        need(pos, len, op == 'X' ? "BINUNICODE" : op == 'B' ? "BINBYTES" : "a string or long");
        i += static_cast<std::size_t>(len);
        break;
      }
      case 0x8d: case 0x8e: case 0x96: {  // 8-byte lengths
        need(pos, 8, "an 8-byte length");
        const std::uint64_t len = u64(d + i);
        i += 8;
        need(pos, len, "BINUNICODE8/BINBYTES8/BYTEARRAY8");
        i += static_cast<std::size_t>(len);
        break;
      }
      case 'I': case 'L': case 'S': case 'V': case 'F': case 'P':
        line(pos, "a text argument");
        break;
      case 'g': case 'p': {  // GET, PUT with a decimal index
        const std::size_t start = i;
        line(pos, op == 'g' ? "GET" : "PUT");
        std::uint64_t id = 0;
        for (std::size_t k = start; k + 1 < i; ++k) {
          if (d[k] < '0' || d[k] > '9' || id > (1ull << 40))
            fail(at(pos) + "a memo index that is not a small decimal number");
          id = id * 10 + (d[k] - '0');
        }
        if (op == 'g') {
          memo_get(pos, id);
        } else {
          memo_put(pos, id);
        }
        break;
      }
      case 'c': case 'i':  // GLOBAL, INST: module and name lines
        line(pos, "GLOBAL");
        line(pos, "GLOBAL");
        break;
      default:
        fail(at(pos) + "unknown pickle opcode 0x" +
             std::string(1, "0123456789abcdef"[op >> 4]) + "0123456789abcdef"[op & 15]);
    }
  }
  fail("no STOP opcode: the pickle is truncated");
}

std::vector<ArchiveEntry> check_torch_archive(const std::string& what,
                                              const std::vector<unsigned char>& bytes) {
  const std::size_t n = bytes.size();
  const unsigned char* d = bytes.data();
  auto bad = [&](const std::string& why) { fail(what + ": " + why); };
  if (n < 22) bad("not a zip archive (" + std::to_string(n) + " bytes)");
  // The end-of-central-directory record: the last signature in the final
  // 22 + 65535 bytes.
  std::size_t end = n;
  for (std::size_t p = n - 22 + 1; p-- > 0 && n - p <= 22 + 65535;) {
    if (u32(d + p) == kEndSig && p + 22 + u16(d + p + 20) == n) {
      end = p;
      break;
    }
  }
  if (end == n) bad("not a zip archive (no end-of-central-directory record)");
  const std::uint32_t count = u16(d + end + 10), cd_size = u32(d + end + 12),
                      cd_offset = u32(d + end + 16);
  if (count == 0xffff || cd_size == 0xffffffffu || cd_offset == 0xffffffffu)
    bad("a zip64 archive (over 4 GB or 65535 entries), not checked");
  if (u16(d + end + 4) != 0 || u16(d + end + 6) != 0 || u16(d + end + 8) != count)
    bad("a multi-disk zip archive");
  if (std::uint64_t(cd_offset) + cd_size > end)
    bad("the central directory (" + std::to_string(cd_size) + " bytes at " +
        std::to_string(cd_offset) + ") runs past its end record at " + std::to_string(end));
  std::vector<ArchiveEntry> entries;
  entries.reserve(count);
  std::size_t p = cd_offset;
  std::vector<unsigned char> inflated;
  for (std::uint32_t e = 0; e < count; ++e) {
    const std::string which = "central directory entry " + std::to_string(e);
    if (p + 46 > std::size_t(cd_offset) + cd_size || u32(d + p) != kCentralSig)
      bad(which + ": no entry where the directory says (byte " + std::to_string(p) + ")");
    const std::uint32_t method = u16(d + p + 10), crc = u32(d + p + 16), csize = u32(d + p + 20),
                        usize = u32(d + p + 24), name_len = u16(d + p + 28),
                        extra_len = u16(d + p + 30), comment_len = u16(d + p + 32),
                        local = u32(d + p + 42);
    const std::size_t next = p + 46 + name_len + extra_len + comment_len;
    if (next > std::size_t(cd_offset) + cd_size) bad(which + ": runs past the directory");
    ArchiveEntry a;
    a.name.assign(reinterpret_cast<const char*>(d + p + 46), name_len);
    const std::string ent = "entry '" + a.name + "'";
    for (unsigned char c : a.name)
      if (c < 0x20 || c > 0x7e) bad(which + ": a name with a control or non-ASCII byte");
    if (a.name.empty() || a.name.find("..") != std::string::npos || a.name.front() == '/')
      bad(ent + ": not a relative name inside the archive");
    if (csize == 0xffffffffu || usize == 0xffffffffu || local == 0xffffffffu)
      bad(ent + ": zip64 sizes, not checked");
    if (method != 0 && method != 8)
      bad(ent + ": compression method " + std::to_string(method) + " (stored 0 and deflate 8 only)");
    if (std::uint64_t(local) + 30 > cd_offset || u32(d + local) != kLocalSig)
      bad(ent + ": no local header at byte " + std::to_string(local));
    const std::uint64_t data = std::uint64_t(local) + 30 + u16(d + local + 26) + u16(d + local + 28);
    if (data + csize > cd_offset)
      bad(ent + ": " + std::to_string(csize) + " bytes at " + std::to_string(data) +
          " run past the entries (central directory at " + std::to_string(cd_offset) + ")");
    a.offset = data;
    a.size = usize;
    a.stored = csize;
    a.crc = crc;
    a.deflated = method == 8;
    const unsigned char* body = d + data;
    std::size_t body_size = csize;
    if (method == 0) {
      if (csize != usize)
        bad(ent + ": stored, but its sizes differ (" + std::to_string(csize) + " and " +
            std::to_string(usize) + ")");
    } else {
      if (std::uint64_t(usize) > 1032ull * csize + 1024)
        bad(ent + ": says " + std::to_string(usize) + " bytes from " + std::to_string(csize) +
            " deflated (beyond deflate's best ratio)");
      if (!inflate_exact(body, csize, inflated, usize))
        bad(ent + ": its deflated bytes do not inflate to the " + std::to_string(usize) +
            " bytes it says");
      body = inflated.data();
      body_size = inflated.size();
    }
    const auto sum = static_cast<std::uint32_t>(
        crc32(crc32(0L, Z_NULL, 0), body, static_cast<uInt>(body_size)));
    if (sum != crc)
      bad(ent + ": CRC-32 mismatch (the file is corrupt: stored " + std::to_string(crc) +
          ", computed " + std::to_string(sum) + ")");
    const std::string_view nm(a.name);
    try {
      if (nm.size() > 4 && nm.substr(nm.size() - 4) == ".pkl") check_pickle(body, body_size);
      if (nm.find("/code/") != std::string_view::npos && nm.size() > 3 &&
          nm.substr(nm.size() - 3) == ".py")
        check_brackets(body, body_size);
    } catch (const std::runtime_error& err) {
      bad(ent + ": " + err.what());
    }
    entries.push_back(std::move(a));
    p = next;
  }
  return entries;
}

std::vector<ArchiveEntry> check_torch_archive_file(const std::string& path,
                                                   const std::string& what_in,
                                                   std::uint64_t max_bytes) {
  const std::string what = what_in.empty() ? "'" + path + "'" : what_in;
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) fail(what + ": cannot be opened");
  const std::streamoff size = f.tellg();
  if (size < 0) fail(what + ": cannot be read");
  if (static_cast<std::uint64_t>(size) > max_bytes)
    fail(what + ": " + std::to_string(size) + " bytes, over the " + std::to_string(max_bytes) +
         " this check reads");
  std::vector<unsigned char> bytes(static_cast<std::size_t>(size));
  f.seekg(0);
  if (size > 0 && !f.read(reinterpret_cast<char*>(bytes.data()), size))
    fail(what + ": cannot be read");
  return check_torch_archive(what, bytes);
}

}  // namespace amflow::policy
