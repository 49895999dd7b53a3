#include "amflow/framework/yaml_tree.hpp"

#include <yaml-cpp/yaml.h>

#include <cerrno>
#include <cstring>
#include <fstream>
#include <regex>
#include <sstream>

namespace amflow {

YNode YNode::scalar(std::string value, Loc loc, bool quoted) {
  YNode n;
  n.kind_ = Kind::kScalar;
  n.text_ = std::move(value);
  n.loc_ = std::move(loc);
  n.quoted_ = quoted;
  return n;
}
YNode YNode::map(Loc loc) {
  YNode n;
  n.kind_ = Kind::kMap;
  n.loc_ = std::move(loc);
  return n;
}
YNode YNode::seq(Loc loc) {
  YNode n;
  n.kind_ = Kind::kSeq;
  n.loc_ = std::move(loc);
  return n;
}

const std::vector<YEntry>& YNode::entries() const { return entries_; }
std::vector<YEntry>& YNode::entries() { return entries_; }

const YEntry* YNode::find_entry(std::string_view key) const {
  for (const auto& e : entries_)
    if (e.key == key) return &e;
  return nullptr;
}
const YNode* YNode::find(std::string_view key) const {
  const YEntry* e = find_entry(key);
  return e ? &e->value : nullptr;
}
YNode* YNode::find(std::string_view key) {
  for (auto& e : entries_)
    if (e.key == key) return &e.value;
  return nullptr;
}
YNode& YNode::set(std::string key, Loc key_loc, YNode value) {
  if (kind_ != Kind::kMap) {
    kind_ = Kind::kMap;
    text_.clear();
    items_.clear();
  }
  for (auto& e : entries_) {
    if (e.key == key) {
      e.value = std::move(value);
      e.key_loc = std::move(key_loc);
      return e.value;
    }
  }
  entries_.push_back({std::move(key), std::move(key_loc), std::move(value)});
  return entries_.back().value;
}
bool YNode::erase(std::string_view key) {
  for (auto it = entries_.begin(); it != entries_.end(); ++it) {
    if (it->key == key) {
      entries_.erase(it);
      return true;
    }
  }
  return false;
}
std::vector<std::string> YNode::keys() const {
  std::vector<std::string> k;
  for (const auto& e : entries_) k.push_back(e.key);
  return k;
}

std::string YNode::describe() const {
  switch (kind_) {
    case Kind::kNull:
      return "nothing (null)";
    case Kind::kScalar:
      return "'" + text_ + "'";
    case Kind::kMap:
      return "a mapping";
    case Kind::kSeq:
      return "a list";
  }
  return "?";
}

namespace {

Loc mark_loc(const std::shared_ptr<const std::string>& file, const YAML::Mark& m) {
  Loc l;
  l.file = file;
  if (m.line >= 0) {
    l.line = m.line + 1;
    l.column = m.column + 1;
  }
  return l;
}

YNode convert(const YAML::Node& n, const std::shared_ptr<const std::string>& file) {
  const Loc loc = mark_loc(file, n.Mark());
  switch (n.Type()) {
    case YAML::NodeType::Scalar:
      return YNode::scalar(n.Scalar(), loc, n.Tag() == "!");
    case YAML::NodeType::Sequence: {
      YNode s = YNode::seq(loc);
      for (const auto& item : n) s.items().push_back(convert(item, file));
      return s;
    }
    case YAML::NodeType::Map: {
      YNode m = YNode::map(loc);
      for (const auto& kv : n) {
        const Loc kl = mark_loc(file, kv.first.Mark());
        if (!kv.first.IsScalar())
          throw ConfigurationError(kl, "", "mapping keys must be plain words");
        const std::string key = kv.first.Scalar();
        if (m.find(key))
          throw ConfigurationError(kl, key, "duplicate key '" + key + "' in the same mapping");
        m.set(key, kl, convert(kv.second, file));
      }
      return m;
    }
    case YAML::NodeType::Null:
    case YAML::NodeType::Undefined: {
      YNode z;
      z.set_loc(loc);
      return z;
    }
  }
  return {};
}

// `${name}` is not valid inside YAML flow collections ('{' and '}' are
// indicators), yet `{ rate: ${ctrl_rate} }` is what users write. Before
// parsing, each reference becomes `$(name)`, of the same length so that
// every column stays right; substitution looks for that form.
std::string protect_variables(const std::string& text) {
  static const std::regex re(R"(\$\{([A-Za-z_][A-Za-z0-9_]*)\})");
  return std::regex_replace(text, re, "$$($1)");
}

YNode parse(const std::string& text, const std::shared_ptr<const std::string>& file) {
  try {
    const YAML::Node root = YAML::Load(protect_variables(text));
    YNode r = convert(root, file);
    if (!r.loc().known()) r.set_loc(Loc{file, 1, 1});
    return r;
  } catch (const YAML::Exception& e) {
    throw ConfigurationError(mark_loc(file, e.mark), "", "invalid YAML: " + e.msg);
  }
}

}  // namespace

YNode load_yaml_file(const std::filesystem::path& path) {
  auto file = std::make_shared<const std::string>(path.string());
  std::ifstream in(path);
  if (!in)
    throw ConfigurationError(Loc{file, 0, 0}, "",
                             "cannot open file: " + std::string(std::strerror(errno)));
  std::stringstream ss;
  ss << in.rdbuf();
  return parse(ss.str(), file);
}

YNode load_yaml_string(const std::string& text, const std::string& origin) {
  return parse(text, std::make_shared<const std::string>(origin));
}

void merge_into(YNode& base, const YNode& over) {
  if (base.is_map() && over.is_map()) {
    for (const auto& e : over.entries()) {
      if (YNode* b = base.find(e.key)) {
        merge_into(*b, e.value);
      } else {
        base.set(e.key, e.key_loc, e.value);
      }
    }
    return;
  }
  base = over;
}

namespace {
void emit(YAML::Emitter& out, const YNode& n) {
  switch (n.kind()) {
    case YNode::Kind::kNull:
      out << YAML::Null;
      break;
    case YNode::Kind::kScalar:
      if (n.quoted())
        out << YAML::DoubleQuoted << n.text();
      else
        out << n.text();
      break;
    case YNode::Kind::kSeq: {
      // Short lists of scalars on one line, anything else one item per line.
      bool flat = true;
      std::size_t len = 0;
      for (const auto& i : n.items()) {
        flat = flat && i.is_scalar();
        len += i.text().size() + 2;
      }
      flat = flat && len <= 72;
      if (flat) out << YAML::Flow;
      out << YAML::BeginSeq;
      for (const auto& i : n.items()) emit(out, i);
      out << YAML::EndSeq;
      break;
    }
    case YNode::Kind::kMap:
      out << YAML::BeginMap;
      for (const auto& e : n.entries()) {
        out << YAML::Key << e.key << YAML::Value;
        emit(out, e.value);
      }
      out << YAML::EndMap;
      break;
  }
}
}  // namespace

std::string to_yaml(const YNode& node) {
  YAML::Emitter out;
  emit(out, node);
  return std::string(out.c_str()) + "\n";
}

}  // namespace amflow
