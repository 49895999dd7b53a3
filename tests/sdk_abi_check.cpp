// The SDK's binary-interface record: a hash of every header under
// sdk/include/amflow/ (sorted paths; comments and whitespace normalized away,
// so doc edits do not count) and the ABI version it was taken at, kept in
// sdk/abi.txt. The test `sdk_abi_record` fails when the headers change
// without AMFLOW_SDK_ABI_VERSION changing, or when the version changes
// without the record following.
//
//   sdk_abi_check <source dir>           check the record (the test)
//   sdk_abi_check <source dir> --write   rewrite it (scripts/update_sdk_abi.sh)
//
// Self-contained (standard library and version.hpp only) so that the script
// can compile it without a build tree.
#include <algorithm>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <vector>

#include "amflow/version.hpp"

namespace fs = std::filesystem;

namespace {

constexpr const char* kRecord = "sdk/abi.txt";
constexpr const char* kHeaders = "sdk/include/amflow";

/// The text without comments, with every run of whitespace turned into one
/// space (none at the ends). String and character literals are kept as they
/// are.
std::string normalize(const std::string& s) {
  std::string out;
  bool pending_space = false;
  const auto put = [&](char c) {
    if (pending_space && !out.empty()) out += ' ';
    pending_space = false;
    out += c;
  };
  for (std::size_t i = 0; i < s.size();) {
    const char c = s[i];
    if (c == '/' && i + 1 < s.size() && s[i + 1] == '/') {
      while (i < s.size() && s[i] != '\n') ++i;
      pending_space = true;
    } else if (c == '/' && i + 1 < s.size() && s[i + 1] == '*') {
      const auto end = s.find("*/", i + 2);
      i = end == std::string::npos ? s.size() : end + 2;
      pending_space = true;
    } else if (c == '"' || c == '\'') {
      put(c);
      for (++i; i < s.size() && s[i] != c; ++i) {
        out += s[i];
        if (s[i] == '\\' && i + 1 < s.size()) out += s[++i];
      }
      if (i < s.size()) out += s[i++];
    } else if (c == ' ' || c == '\t' || c == '\n' || c == '\r' || c == '\f' || c == '\v') {
      pending_space = true;
      ++i;
    } else {
      put(c);
      ++i;
    }
  }
  return out;
}

std::uint64_t fnv1a(std::uint64_t h, const std::string& s) {
  for (const char c : s) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  return h;
}

std::string read(const fs::path& p) {
  std::ifstream f(p, std::ios::binary);
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

std::string headers_hash(const fs::path& root) {
  std::vector<std::string> files;
  for (const auto& e : fs::recursive_directory_iterator(root / kHeaders))
    if (e.is_regular_file()) files.push_back(fs::relative(e.path(), root).generic_string());
  std::sort(files.begin(), files.end());
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const auto& f : files) {
    h = fnv1a(h, f);
    h = fnv1a(h, std::string(1, '\0'));
    h = fnv1a(h, normalize(read(root / f)));
    h = fnv1a(h, std::string(1, '\0'));
  }
  char buf[24];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(h));
  return buf;
}

}  // namespace

int main(int argc, char** argv) {
  if (argc < 2 || argc > 3 || (argc == 3 && std::string(argv[2]) != "--write")) {
    std::cerr << "usage: " << argv[0] << " <source dir> [--write]\n";
    return 2;
  }
  const fs::path root = argv[1];
  const unsigned version = AMFLOW_SDK_ABI_VERSION;
  const std::string hash = headers_hash(root);
  if (argc == 3) {
    std::ofstream f(root / kRecord);
    f << "# The SDK's binary-interface record, checked by the test sdk_abi_record: the\n"
         "# hash of sdk/include/amflow/ (comments and whitespace aside) at this ABI\n"
         "# version. Written by scripts/update_sdk_abi.sh; do not edit by hand.\n"
      << "abi_version " << version << "\nheaders " << hash << "\n";
    std::cout << "wrote " << (root / kRecord).string() << ": abi_version " << version
              << ", headers " << hash << "\n";
    return f ? 0 : 1;
  }
  std::ifstream f(root / kRecord);
  if (!f) {
    std::cerr << "no " << kRecord << ": run scripts/update_sdk_abi.sh\n";
    return 1;
  }
  unsigned recorded_version = 0;
  std::string recorded_hash, line;
  while (std::getline(f, line)) {
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    if (key == "abi_version") ls >> recorded_version;
    if (key == "headers") ls >> recorded_hash;
  }
  if (recorded_version != version) {
    std::cerr << "ABI version changed: AMFLOW_SDK_ABI_VERSION is " << version << " but " << kRecord
              << " records " << recorded_version
              << ": update the record with scripts/update_sdk_abi.sh\n";
    return 1;
  }
  if (recorded_hash != hash) {
    std::cerr << "SDK headers changed (hash " << hash << ", recorded " << recorded_hash
              << " at ABI version " << version << "): bump AMFLOW_SDK_ABI_VERSION in "
              << "sdk/include/amflow/version.hpp and run scripts/update_sdk_abi.sh (if the "
                 "change truly cannot affect a built plugin, run the script alone)\n";
    return 1;
  }
  std::cout << "SDK ABI record up to date: abi_version " << version << ", headers " << hash << "\n";
  return 0;
}
