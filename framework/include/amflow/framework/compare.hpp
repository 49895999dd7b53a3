#pragma once
/// @file
/// `amflow compare`: the same pipeline under several variants on the same
/// seeds (paired), run in parallel processes, summarised with confidence
/// intervals and paired significance tests.

#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace amflow {

struct CompareVariant {
  std::string name;
  bool from_pipeline = true;      ///< a `variants:` entry, else ad hoc
  std::vector<std::string> sets;  ///< ad hoc: key=value overrides
};

struct CompareOptions {
  std::filesystem::path pipeline;
  std::vector<std::string> sets;   ///< applied to every variant
  std::vector<std::string> only;   ///< pipeline variants to use (empty: all)
  std::vector<std::string> adhoc;  ///< "name:key=value,key=value"
  int seeds = 10;
  std::optional<std::uint64_t> first_seed;  ///< none: the pipeline's clock.seed
  int jobs = 1;
  std::filesystem::path out_root = "runs";
  std::filesystem::path exe;  ///< the amflow executable to run
  bool progress = true;
};

/// Parses "name:key=value,key=value" (commas inside [] or {} do not split).
/// @throws ConfigurationError
CompareVariant parse_adhoc_variant(const std::string& spec);

/// Runs the comparison and writes compare.json and compare.md into a new
/// folder `<out_root>/<name>/compare-<timestamp>/` (returned through
/// `folder`). Returns the process exit status (0 if every run completed,
/// 1 if some failed, 2 for invalid input). @throws ConfigurationError
int run_compare(const CompareOptions& opts, std::filesystem::path* folder);

}  // namespace amflow
