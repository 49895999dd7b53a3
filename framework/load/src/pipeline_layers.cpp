// The layers of a pipeline document, in the order they apply: included
// files (then the including file), the chosen variant, the --set overrides.
// Mappings merge key by key, so a layer that changes one parameter or one
// input of a node says only that.
#include <algorithm>
#include <charconv>
#include <set>

#include "pipeline_internal.hpp"

namespace fs = std::filesystem;

namespace amflow {

namespace {
[[noreturn]] void fail(const Loc& l, const std::string& path, const std::string& msg) {
  throw ConfigurationError(l, path, msg);
}
bool same_loc(const Loc& a, const Loc& b) {
  if (a.line != b.line || a.column != b.column) return false;
  if (!a.file || !b.file) return a.file == b.file;
  return a.file == b.file || *a.file == *b.file;
}

// "; did you mean 'pipelines/peg_in_hole_outdoor.yaml'?" for a missing
// file: the nearest *.yaml of its folder by name (as for unknown keys),
// named as the user wrote its folder; "" if none is near.
std::string nearest_yaml(const fs::path& file) {
  const fs::path dir = file.parent_path();
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir.empty() ? fs::path(".") : dir, ec)) {
    const auto ext = e.path().extension();
    if ((ext == ".yaml" || ext == ".yml") && e.is_regular_file(ec))
      names.push_back(e.path().filename().string());
  }
  std::sort(names.begin(), names.end());
  const std::string hint = did_you_mean(file.filename().string(), names);
  if (hint.empty()) return "";
  // "; did you mean 'NAME'?": NAME with its folder.
  const auto a = hint.find('\'') + 1;
  return "; did you mean '" + (dir / hint.substr(a, hint.rfind('\'') - a)).string() + "'?";
}
}  // namespace

namespace detail {

// ---------------------------------------------------------------- layer log

void LayerLog::before(const YNode& doc) {
  snap_.clear();
  const YNode* nodes = doc.find("nodes");
  if (!nodes || !nodes->is_map()) return;
  for (const auto& e : nodes->entries()) {
    if (!e.value.is_map()) continue;
    Snapshot s;
    if (const YNode* t = e.value.find("type"); t && t->is_scalar()) s.type = t->text();
    for (const char* section : {"params", "inputs"})
      if (const YNode* m = e.value.find(section); m && m->is_map())
        for (const auto& p : m->entries()) s.entries.push_back({section, p.key, p.value.loc()});
    snap_.emplace(e.key, std::move(s));
  }
}

void LayerLog::after(const YNode& doc, const std::string& layer) {
  const YNode* nodes = doc.find("nodes");
  for (const auto& [name, s] : snap_) {
    const YEntry* now = nodes && nodes->is_map() ? nodes->find_entry(name) : nullptr;
    if (!now) continue;
    if (now->value.is_null()) {
      removals.push_back({name, layer, now->value.loc()});
      continue;
    }
    if (!now->value.is_map()) continue;
    const YNode* t = now->value.find("type");
    if (!t || !t->is_scalar() || s.type.empty() || t->text() == s.type) continue;
    TypeChange c{name, s.type, t->text(), layer, t->loc(), {}};
    for (const auto& entry : s.entries) {
      const YNode* m = now->value.find(entry.section);
      const YNode* v = m && m->is_map() ? m->find(entry.key) : nullptr;
      if (v && same_loc(v->loc(), entry.loc)) c.inherited.push_back(entry);
    }
    changes.push_back(std::move(c));
  }
  snap_.clear();
}

void LayerLog::settle(const YNode& doc) {
  const YNode* nodes = doc.find("nodes");
  std::vector<NodeRemoval> kept;
  for (auto& r : removals) {
    const YNode* n = nodes && nodes->is_map() ? nodes->find(r.node) : nullptr;
    if (n && n->is_null()) kept.push_back(std::move(r));
  }
  // A node removed twice keeps the first removal that still stands.
  std::set<std::string> seen;
  removals.clear();
  for (auto& r : kept)
    if (seen.insert(r.node).second) removals.push_back(std::move(r));
}

// ---------------------------------------------------------------- includes

namespace {

// `plugins:` lists are joined across includes (a node type needs its
// plugin; one loaded and not used costs little), everything else merges.
void merge_layer(YNode& base, const YNode& over, const std::string& layer, LayerLog& log) {
  std::vector<YNode> joined;
  const YNode* bp = base.find("plugins");
  const YNode* op = over.find("plugins");
  const bool join_plugins = bp && op && bp->is_seq() && op->is_seq();
  YNode plugins;
  if (join_plugins) {
    plugins = *bp;
    for (const auto& p : op->items()) {
      const bool have = std::any_of(plugins.items().begin(), plugins.items().end(),
                                    [&](const YNode& q) { return q.text() == p.text(); });
      if (!have) plugins.items().push_back(p);
    }
    plugins.set_loc(op->loc());
  }
  log.before(base);
  merge_into(base, over);
  log.after(base, layer);
  if (join_plugins) *base.find("plugins") = std::move(plugins);
}

YNode load_included(const fs::path& file, std::vector<fs::path>& stack, const Loc& from,
                    LayerLog& log) {
  std::error_code ec;
  const fs::path canon = fs::weakly_canonical(file, ec);
  if (!fs::exists(canon)) {
    if (from.known())
      fail(from, "include", "included file '" + file.string() + "' not found" + nearest_yaml(file));
    fail(Loc{std::make_shared<const std::string>(file.string()), 0, 0}, "",
         "pipeline file not found" + nearest_yaml(file));
  }
  if (std::find(stack.begin(), stack.end(), canon) != stack.end()) {
    std::string chain;
    for (const auto& s : stack) chain += s.filename().string() + " -> ";
    fail(from, "include", "include cycle: " + chain + canon.filename().string());
  }
  YNode doc = load_yaml_file(canon);
  if (!doc.is_map())
    fail(doc.loc(), "", "a pipeline file must be a mapping, got " + doc.describe());
  const YNode* inc = doc.find("include");
  if (!inc) return doc;
  std::vector<const YNode*> items;
  if (inc->is_scalar())
    items.push_back(inc);
  else if (inc->is_seq())
    for (const auto& i : inc->items()) items.push_back(&i);
  else
    fail(inc->loc(), "include", "expected a file name or a list of file names");
  stack.push_back(canon);
  YNode merged = YNode::map(doc.loc());
  for (const YNode* i : items) {
    if (!i->is_scalar()) fail(i->loc(), "include", "expected a file name, got " + i->describe());
    const std::string& rel = i->text();
    const fs::path p = fs::path(rel).is_absolute() ? fs::path(rel) : canon.parent_path() / rel;
    YNode sub = load_included(p, stack, i->loc(), log);
    sub.erase("include");
    merge_layer(merged, sub, "included file '" + p.filename().string() + "'", log);
  }
  stack.pop_back();
  YNode self = doc;
  self.erase("include");
  merge_layer(merged, self, "file '" + canon.filename().string() + "'", log);
  return merged;
}

}  // namespace

YNode load_with_includes(const fs::path& file, LayerLog& log) {
  std::vector<fs::path> stack;
  return load_included(file, stack, Loc{}, log);
}

// ---------------------------------------------------------------- variants

std::vector<VariantConfig> parse_variants(const YNode& doc, std::vector<Diagnostic>& diags) {
  std::vector<VariantConfig> out;
  const YNode* vs = doc.find("variants");
  if (!vs || vs->is_null()) return out;
  if (!vs->is_map()) {
    diags.push_back({vs->loc(), "variants", "expected a mapping of variant names to overrides"});
    return out;
  }
  for (const auto& v : vs->entries()) {
    VariantConfig vc;
    vc.name = v.key;
    vc.loc = v.key_loc;
    if (!v.value.is_map()) {
      diags.push_back({v.value.loc(), "variants." + v.key,
                       "expected a mapping of key paths to values, e.g. "
                       "{nodes.controller.type: ik_controller}"});
      continue;
    }
    for (const auto& s : v.value.entries()) {
      vc.sets.emplace_back(s.key, s.value);
      vc.set_locs.push_back(s.key_loc);
    }
    out.push_back(std::move(vc));
  }
  return out;
}

namespace {

void apply_variant(YNode& doc, const VariantConfig& v, LayerLog* log,
                   std::vector<Diagnostic>& diags) {
  if (log) log->before(doc);
  for (std::size_t i = 0; i < v.sets.size(); ++i)
    collect(diags, [&] { apply_set(doc, v.sets[i].first, v.sets[i].second, v.set_locs[i]); });
  if (log) log->after(doc, "variant '" + v.name + "' (" + v.loc.str() + ")");
}

void apply_command_line_set(YNode& doc, const std::string& s, LayerLog& log,
                            std::vector<Diagnostic>& diags) {
  const auto origin = std::make_shared<const std::string>("--set " + s);
  const Loc loc{origin, 0, 0};
  const auto eq = s.find('=');
  if (eq == std::string::npos || eq == 0) {
    diags.push_back({loc, "", "expected KEY=VALUE (e.g. nodes.controller.params.horizon=30)"});
    return;
  }
  collect(diags, [&] {
    const std::string text = s.substr(eq + 1);
    YNode v = load_yaml_string(text, "--set " + s);
    auto set_loc = [&](auto&& self, YNode& n) -> void {
      n.set_loc(loc);
      for (auto& e : n.entries()) {
        e.key_loc = loc;
        self(self, e.value);
      }
      for (auto& i : n.items()) self(self, i);
    };
    set_loc(set_loc, v);
    // "KEY=" is an empty string; "KEY=null" (or ~) is null: it removes a
    // node or disconnects an input.
    if (v.is_null() && text.find_first_not_of(" \t") == std::string::npos)
      v = YNode::scalar("", loc);
    log.before(doc);
    apply_set(doc, s.substr(0, eq), std::move(v), loc);
    log.after(doc, "--set " + s);
  });
}

}  // namespace

void apply_overrides(YNode& doc, const std::vector<VariantConfig>& variants,
                     const LoadOptions& opts, LayerLog& log, std::vector<Diagnostic>& diags) {
  if (!opts.variant.empty()) {
    const VariantConfig* found = nullptr;
    std::vector<std::string> names;
    for (const auto& v : variants) {
      names.push_back(v.name);
      if (v.name == opts.variant) found = &v;
    }
    if (!found) {
      diags.push_back({Loc{std::make_shared<const std::string>("--variant"), 0, 0}, "",
                       "unknown variant '" + opts.variant + "'" +
                           did_you_mean(opts.variant, names) +
                           "; defined: " + (names.empty() ? "(none)" : join(names))});
    } else {
      apply_variant(doc, *found, &log, diags);
    }
  } else {
    // Even when not applied, every variant's paths must be valid.
    for (const auto& v : variants) {
      YNode scratch = doc;
      apply_variant(scratch, v, nullptr, diags);
    }
  }
  for (const auto& s : opts.sets) apply_command_line_set(doc, s, log, diags);
  log.settle(doc);
}

}  // namespace detail

// ---------------------------------------------------------------- --set paths

void apply_set(YNode& root, const std::string& path, YNode value, const Loc& loc) {
  if (path.empty()) fail(loc, "", "empty key path");
  std::vector<std::string> parts;
  std::size_t pos = 0;
  while (true) {
    const auto dot = path.find('.', pos);
    parts.push_back(path.substr(pos, dot == std::string::npos ? std::string::npos : dot - pos));
    if (dot == std::string::npos) break;
    pos = dot + 1;
  }
  YNode* cur = &root;
  std::string walked;
  for (std::size_t i = 0; i < parts.size(); ++i) {
    const std::string& k = parts[i];
    if (k.empty()) fail(loc, path, "empty component in key path '" + path + "'");
    const bool last = i + 1 == parts.size();
    const std::string here = walked.empty() ? k : walked + "." + k;
    if (cur->is_seq()) {
      std::size_t idx = 0;
      const auto r = std::from_chars(k.data(), k.data() + k.size(), idx);
      if (r.ec != std::errc() || r.ptr != k.data() + k.size() || idx >= cur->items().size())
        fail(loc, path,
             "'" + (walked.empty() ? std::string("(root)") : walked) + "' is a list of " +
                 std::to_string(cur->items().size()) + " items; '" + k + "' is not a valid index");
      if (last) {
        cur->items()[idx] = std::move(value);
        return;
      }
      cur = &cur->items()[idx];
    } else {
      if (!cur->is_map() && !cur->is_null())
        fail(loc, path, "'" + walked + "' is " + cur->describe() + ", not a mapping");
      if (cur->is_null()) *cur = YNode::map(loc);
      YNode* next = cur->find(k);
      if (last) {
        // A mapping merges into the mapping it replaces, key by key, as an
        // included file does: a layer says only what it changes.
        if (next && next->is_map() && value.is_map())
          merge_into(*next, value);
        else
          cur->set(k, loc, std::move(value));
        return;
      }
      if (!next) {
        // Containers that may legitimately be absent are created; anything
        // else is a typo in the path (a node or key that does not exist).
        static const std::set<std::string> creatable = {"params",   "inputs", "vars", "clock",
                                                        "variants", "faults", "video"};
        if (!creatable.count(k)) {
          const auto keys = cur->keys();
          fail(loc, path,
               "no key '" + k + "' under '" + (walked.empty() ? "(root)" : walked) + "'" +
                   did_you_mean(k, keys) +
                   "; existing keys: " + (keys.empty() ? "(none)" : join(keys)));
        }
        next = &cur->set(k, loc, YNode::map(loc));
      }
      cur = next;
    }
    walked = here;
  }
}

}  // namespace amflow
