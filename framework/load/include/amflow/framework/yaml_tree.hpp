#pragma once
/// @file
/// A YAML document tree that remembers where every value came from (file,
/// line, column), so that merging includes, substituting ${vars} and
/// applying --set overrides never lose the location an error must report.

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

#include "amflow/framework/diagnostics.hpp"

namespace amflow {

class YNode;

/// One key of a mapping.
struct YEntry;

/// A YAML value: null, scalar, mapping (ordered) or sequence.
class YNode {
 public:
  enum class Kind { kNull, kScalar, kMap, kSeq };

  YNode() = default;
  static YNode scalar(std::string value, Loc loc, bool quoted = false);
  static YNode map(Loc loc);
  static YNode seq(Loc loc);

  Kind kind() const { return kind_; }
  bool is_null() const { return kind_ == Kind::kNull; }
  bool is_scalar() const { return kind_ == Kind::kScalar; }
  bool is_map() const { return kind_ == Kind::kMap; }
  bool is_seq() const { return kind_ == Kind::kSeq; }
  const Loc& loc() const { return loc_; }
  void set_loc(Loc l) { loc_ = std::move(l); }
  /// The scalar text (kScalar only).
  const std::string& text() const { return text_; }
  /// True if the scalar was written in quotes (so "1" stays a string).
  bool quoted() const { return quoted_; }
  void set_text(std::string t) { text_ = std::move(t); }

  // Mapping access.
  const std::vector<YEntry>& entries() const;
  std::vector<YEntry>& entries();
  const YNode* find(std::string_view key) const;
  YNode* find(std::string_view key);
  const YEntry* find_entry(std::string_view key) const;
  /// Sets (or adds at the end) a key.
  YNode& set(std::string key, Loc key_loc, YNode value);
  bool erase(std::string_view key);
  std::vector<std::string> keys() const;

  // Sequence access.
  const std::vector<YNode>& items() const { return items_; }
  std::vector<YNode>& items() { return items_; }

  /// "mapping", "sequence", "scalar 'x'", "null": for error messages.
  std::string describe() const;

 private:
  Kind kind_ = Kind::kNull;
  Loc loc_;
  std::string text_;
  bool quoted_ = false;
  std::vector<YEntry> entries_;
  std::vector<YNode> items_;
};

struct YEntry {
  std::string key;
  Loc key_loc;
  YNode value;
};

/// Parses a YAML file. @throws ConfigurationError (missing file, syntax
/// error with its line and column).
YNode load_yaml_file(const std::filesystem::path& path);
/// Parses YAML text; `origin` names it in locations.
YNode load_yaml_string(const std::string& text, const std::string& origin);

/// Deep merge: mappings merge key by key, `over` wins; anything else is
/// replaced by `over`.
void merge_into(YNode& base, const YNode& over);

/// Emits the tree as YAML text (for the resolved pipeline.yaml).
std::string to_yaml(const YNode& node);

}  // namespace amflow
