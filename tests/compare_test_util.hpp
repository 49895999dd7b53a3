#pragma once
// Reading a comparison folder in the compare tests (test_compare.cpp,
// test_compare_slurm.cpp).
#include <filesystem>
#include <fstream>
#include <iterator>
#include <nlohmann/json.hpp>
#include <string>

namespace amflow::test {

inline std::string read_text(const std::filesystem::path& p) {
  std::ifstream f(p);
  return {std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>()};
}

inline nlohmann::json compare_json(const std::filesystem::path& folder) {
  return nlohmann::json::parse(read_text(folder / "compare.json"));
}

}  // namespace amflow::test
