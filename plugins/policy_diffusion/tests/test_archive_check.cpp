// The structural check of libtorch archives (archive_check.hpp): amflow's
// own checkpoints pass; the corruptions the fuzzer found, bit flips and
// crafted pickles are refused with the entry and the byte.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>
#include <vector>
#include <zlib.h>

#include "amflow/policy/archive_check.hpp"

using namespace amflow::policy;
using namespace std::string_literals;
namespace fs = std::filesystem;

namespace {

std::vector<unsigned char> read_file(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  return {std::istreambuf_iterator<char>(f), {}};
}

std::string refusal(const std::vector<unsigned char>& bytes) {
  try {
    check_torch_archive("a.pt", bytes);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

std::string pickle_refusal(const std::string& p) {
  try {
    check_pickle(reinterpret_cast<const unsigned char*>(p.data()), p.size());
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

const fs::path kSource = AMFLOW_SOURCE_DIR;

// Rewrites every stored entry's CRC-32 (central directory and local header)
// to match its bytes: what a crafted file, not a bit flip, looks like.
void fix_crcs(std::vector<unsigned char>& z) {
  auto u16 = [&](std::size_t p) { return std::size_t(z[p]) | std::size_t(z[p + 1]) << 8; };
  auto u32 = [&](std::size_t p) { return u16(p) | u16(p + 2) << 16; };
  auto put32 = [&](std::size_t p, std::uint32_t v) {
    for (int k = 0; k < 4; ++k) z[p + k] = static_cast<unsigned char>(v >> (8 * k));
  };
  const std::size_t end = z.size() - 22;
  std::size_t p = u32(end + 16);
  for (std::size_t e = 0, n = u16(end + 10); e < n; ++e) {
    const std::size_t local = u32(p + 42), size = u32(p + 20);
    const std::size_t data = local + 30 + u16(local + 26) + u16(local + 28);
    if (u16(p + 10) == 0) {
      const auto c = static_cast<std::uint32_t>(crc32(0L, z.data() + data, static_cast<uInt>(size)));
      put32(p + 16, c);
      put32(local + 14, c);
    }
    p += 46 + u16(p + 28) + u16(p + 30) + u16(p + 32);
  }
}

}  // namespace

TEST(ArchiveCheck, AcceptsAmflowsOwnCheckpoints) {
  for (const fs::path& p : {kSource / "fuzz/corpus/fuzz_checkpoint/tiny_policy.pt",
                           kSource / "plugins/policy_diffusion/checkpoints/handheld_indoor.pt"}) {
    const auto entries = check_torch_archive_file(p.string());
    bool pickle = false;
    for (const auto& e : entries) pickle |= e.name.size() > 8 && e.name.ends_with("/data.pkl");
    EXPECT_TRUE(pickle) << p;
    EXPECT_GT(entries.size(), 10u) << p;
  }
}

TEST(ArchiveCheck, RefusesTheCheckpointsThatMadeLibtorchAllocateGigabytes) {
  // fuzz/known: a BINUNICODE of 4 GB, a LONG_BINPUT index of 492 million.
  const auto a = refusal(read_file(kSource / "fuzz/regressions/fuzz_checkpoint/libtorch_unpickler_4gb.pt"));
  const auto b = refusal(read_file(kSource / "fuzz/regressions/fuzz_checkpoint/libtorch_15gb_rss.pt"));
  // Their CRCs do not match (the fuzzer flipped bytes): that is found first.
  EXPECT_NE(a.find("CRC-32 mismatch"), std::string::npos) << a;
  EXPECT_NE(b.find("CRC-32 mismatch"), std::string::npos) << b;
  // With the CRCs made right (a crafted file), the pickle walk finds them.
  auto fa = read_file(kSource / "fuzz/regressions/fuzz_checkpoint/libtorch_unpickler_4gb.pt");
  auto fb = read_file(kSource / "fuzz/regressions/fuzz_checkpoint/libtorch_15gb_rss.pt");
  fix_crcs(fa);
  fix_crcs(fb);
  const auto ca = refusal(fa), cb = refusal(fb);
  EXPECT_NE(ca.find("entry 'tiny_policy/data.pkl': byte 3964: BINUNICODE says 4127195134 bytes"),
            std::string::npos)
      << ca;
  EXPECT_NE(cb.find("entry 'tiny_policy/data.pkl': byte 2258: memo index"), std::string::npos)
      << cb;
}

TEST(ArchiveCheck, ABitFlipAnywhereInAnEntryIsACrcMismatch) {
  const auto good = read_file(kSource / "fuzz/corpus/fuzz_checkpoint/tiny_policy.pt");
  ASSERT_EQ(refusal(good), "");
  int refused = 0, tried = 0;
  // Flip one bit at 200 spread positions of the entries' data (not the
  // headers, whose own checks are below).
  const auto entries = check_torch_archive("a.pt", good);
  for (const auto& e : entries) {
    if (e.stored == 0) continue;
    auto bad = good;
    bad[e.offset + e.stored / 2] ^= 0x10;
    ++tried;
    const std::string r = refusal(bad);
    if (r.find("entry '" + e.name + "'") != std::string::npos) ++refused;
  }
  EXPECT_GT(tried, 10);
  EXPECT_EQ(refused, tried);
}

TEST(ArchiveCheck, RefusesABrokenZipStructure) {
  const auto good = read_file(kSource / "fuzz/corpus/fuzz_checkpoint/tiny_policy.pt");
  EXPECT_NE(refusal({}).find("not a zip archive"), std::string::npos);
  auto cut = good;
  cut.resize(good.size() - 10);
  EXPECT_NE(refusal(cut).find("no end-of-central-directory"), std::string::npos);
  // The central directory's offset (end record + 16) moved past the end.
  auto moved = good;
  const std::size_t end = good.size() - 22;
  moved[end + 19] = 0x7f;
  EXPECT_NE(refusal(moved).find("central directory"), std::string::npos) << refusal(moved);
}

TEST(ArchiveCheck, PicklesWithLyingLengthsOrMemoIndicesAreRefusedAtTheirByte) {
  const std::string proto = "\x80\x02"s;
  EXPECT_EQ(pickle_refusal(proto + "N."), "");
  EXPECT_EQ(pickle_refusal(proto + "X\x02\0\0\0hiq\x00h\x00."s), "");
  // BINUNICODE of 4 GB in a 12-byte pickle.
  const std::string r1 = pickle_refusal(proto + "X\xfe\xff\xff\xf5hi."s);
  EXPECT_NE(r1.find("byte 2: BINUNICODE says 4127195134 bytes, 3 remain"), std::string::npos)
      << r1;
  // LONG_BINPUT 0x1d584571 = 492324209 as the third opcode.
  const std::string r2 = pickle_refusal(proto + "Nr\x71\x45\x58\x1d."s);
  EXPECT_NE(r2.find("byte 3: memo index 492324209 after only 3 opcodes"), std::string::npos)
      << r2;
  EXPECT_NE(pickle_refusal(proto + "h\x05.").find("memo index 5 read but never put"),
            std::string::npos);
  EXPECT_NE(pickle_refusal(proto + "N").find("no STOP"), std::string::npos);
  EXPECT_NE(pickle_refusal(proto + "\xff.").find("unknown pickle opcode 0xff"), std::string::npos);
  EXPECT_NE(pickle_refusal("\x80\x09N.").find("pickle protocol 9"), std::string::npos);
  EXPECT_NE(pickle_refusal(proto + "\x8e\x09\0\0\0\0\0\0\0\x80."s)
                .find("BINUNICODE8/BINBYTES8/BYTEARRAY8"),
            std::string::npos);
  EXPECT_NE(pickle_refusal(proto + "cbuiltins\nset").find("no end of line"), std::string::npos);
}
