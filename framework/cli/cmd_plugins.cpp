// `amflow plugins`: every plugin on the search path, its commands, sinks,
// node types, ports and parameters (as text or --json).
#include <cmath>
#include <cstdio>
#include <iostream>
#include <map>
#include <nlohmann/json.hpp>

#include "amflow/framework/commands.hpp"
#include "amflow/framework/graph.hpp"
#include "amflow/framework/plugin_index.hpp"
#include "amflow/framework/plugin_registry.hpp"
#include "cli.hpp"

namespace fs = std::filesystem;

namespace amflow::cli {

namespace {

nlohmann::json param_json(const ParamSpec& p) {
  nlohmann::json j;
  j["name"] = p.name;
  j["type"] = to_string(p.type);
  j["doc"] = p.doc;
  if (!p.unit.empty()) j["unit"] = p.unit;
  if (p.default_value)
    j["default"] = param_to_string(*p.default_value);
  else
    j["required"] = true;
  if (std::isfinite(p.min)) j["min"] = p.min;
  if (std::isfinite(p.max)) j["max"] = p.max;
  if (!p.choices.empty()) j["choices"] = p.choices;
  if (p.list_size >= 0) j["size"] = p.list_size;
  return j;
}

using CommandsOf = std::map<const LoadedPlugin*, std::vector<PluginCommand>>;

nlohmann::json node_type_json(const std::string& t, const NodeTypeEntry& e) {
  nlohmann::json tj;
  tj["name"] = t;
  tj["doc"] = e.spec.doc();
  if (e.spec.default_rate() > 0) tj["default_rate"] = e.spec.default_rate();
  tj["inputs"] = nlohmann::json::array();
  for (const auto& in : e.spec.inputs())
    tj["inputs"].push_back({{"name", in.name},
                            {"type", std::string(in.type->name)},
                            {"doc", in.doc},
                            {"required", in.options.required},
                            {"feedthrough", in.options.feedthrough},
                            {"queue", in.options.queue}});
  tj["outputs"] = nlohmann::json::array();
  for (const auto& out : e.spec.outputs()) {
    tj["outputs"].push_back(
        {{"name", out.name}, {"type", std::string(out.type->name)}, {"doc", out.doc}});
    if (!out.unit.empty()) tj["outputs"].back()["unit"] = out.unit;
  }
  tj["params"] = nlohmann::json::array();
  for (const auto& pr : e.spec.params()) tj["params"].push_back(param_json(pr));
  return tj;
}

// `amflow plugins --json`.
void print_json(const PluginRegistry& reg, CommandsOf& commands,
                const std::vector<std::string>& errors) {
  nlohmann::json j;
  j["search_path"] = nlohmann::json::array();
  for (const auto& d : reg.search_dirs()) j["search_path"].push_back(d.string());
  j["data_dir"] = data_dir().string();
  j["plugins"] = nlohmann::json::array();
  for (const auto& p : reg.plugins()) {
    nlohmann::json pj;
    pj["name"] = p->name;
    pj["version"] = p->version;
    pj["path"] = p->path.string();
    pj["commands"] = nlohmann::json::array();
    for (const auto& c : commands[p.get()])
      pj["commands"].push_back({{"name", c.name}, {"help", c.help}});
    pj["node_types"] = nlohmann::json::array();
    for (const auto& t : p->node_types)
      pj["node_types"].push_back(node_type_json(t, *reg.find_type(t)));
    j["plugins"].push_back(pj);
  }
  j["errors"] = errors;
  std::cout << j.dump(2) << "\n";
}

void print_node_type(const std::string& t, const NodeTypeEntry& e) {
  std::printf("  node type %s", t.c_str());
  if (e.spec.default_rate() > 0) std::printf("  (default rate %g Hz)", e.spec.default_rate());
  std::printf("\n    %s\n", e.spec.doc().c_str());
  for (const auto& in : e.spec.inputs())
    std::printf("    in  %-18s %-28s %s%s%s\n", in.name.c_str(), std::string(in.type->name).c_str(),
                in.doc.c_str(), in.options.required ? "" : " [optional]",
                in.options.feedthrough ? "" : " [no feedthrough]");
  for (const auto& out : e.spec.outputs())
    std::printf("    out %-18s %-28s %s%s\n", out.name.c_str(), std::string(out.type->name).c_str(),
                out.doc.c_str(), out.unit.empty() ? "" : (" [" + out.unit + "]").c_str());
  for (const auto& pr : e.spec.params()) {
    std::string extra_text;
    auto num = [](double v) {
      char b[32];
      std::snprintf(b, sizeof b, "%g", v);
      return std::string(b);
    };
    if (std::isfinite(pr.min) || std::isfinite(pr.max))
      extra_text += " range [" + num(pr.min) + ", " + num(pr.max) + "]";
    if (!pr.choices.empty()) extra_text += " one of {" + join(pr.choices) + "}";
    std::printf("    param %-16s %-14s = %-12s %s%s%s\n", pr.name.c_str(), to_string(pr.type),
                pr.default_value ? param_to_string(*pr.default_value).c_str() : "(required)",
                pr.doc.c_str(), pr.unit.empty() ? "" : (" [" + pr.unit + "]").c_str(),
                extra_text.c_str());
  }
}

// `amflow plugins` as text.
void print_text(const std::vector<SearchDir>& search, const PluginRegistry& reg,
                CommandsOf& commands) {
  std::printf("search path:\n");
  for (const auto& d : search)
    std::printf("  %s  (%s)%s\n", d.path.c_str(), d.origin.c_str(),
                fs::exists(d.path) ? "" : "  (missing)");
  std::printf("data folder:\n  %s%s\n", data_dir().c_str(),
              fs::exists(data_dir()) ? "" : "  (missing)");
  for (const auto& p : reg.plugins()) {
    std::printf("\nplugin %s %s  (%s)\n", p->name.c_str(), p->version.c_str(), p->path.c_str());
    for (const auto& c : commands[p.get()])
      std::printf("  command amflow %s\n    %s\n", c.name.c_str(), c.help.c_str());
    for (const auto& t : p->node_types) print_node_type(t, *reg.find_type(t));
  }
}

int cmd_plugins(bool json, const std::vector<std::string>& extra) {
  std::vector<SearchDir> search;
  for (const auto& e : extra) search.push_back({e, "--path"});
  for (auto& d : PluginRegistry::explain_search_path({})) search.push_back(std::move(d));
  std::vector<fs::path> dirs;
  for (const auto& d : search) dirs.push_back(d.path);
  PluginRegistry reg(dirs);
  auto errors = reg.load_all();
  CommandsOf commands;
  for (const auto& p : reg.plugins()) {
    try {
      commands[p.get()] = plugin_commands(p);
    } catch (const PluginError& e) {
      errors.push_back(e.what());
    }
  }
  if (json) {
    print_json(reg, commands, errors);
    return kExitOk;
  }
  print_text(search, reg, commands);
  for (const auto& e : errors) std::fprintf(stderr, "\nerror: %s\n", e.c_str());
  return errors.empty() ? kExitOk : kExitInvalid;
}

// `amflow plugins --write-index`: the index of every folder of the search
// path (--path folders first) that holds plugins, each plugin loaded.
int write_indexes(const std::vector<std::string>& extra) {
  std::vector<fs::path> dirs(extra.begin(), extra.end());
  for (auto& d : PluginRegistry::default_search_path({})) dirs.push_back(std::move(d));
  int rc = kExitOk;
  for (const auto& d : dirs) {
    if (PluginRegistry::plugin_files({d}).empty()) continue;
    try {
      const auto entries = PluginIndex::write(d);
      std::size_t refused = 0;
      for (const auto& e : entries) refused += e.error.empty() ? 0 : 1;
      std::printf("%s: %zu plugins%s\n", (d / PluginIndex::kFileName).c_str(), entries.size(),
                  refused ? (" (" + std::to_string(refused) + " refused)").c_str() : "");
    } catch (const std::exception& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      rc = kExitRunFailed;
    }
  }
  return rc;
}

}  // namespace

Command add_plugins(CLI::App& app) {
  struct Args {
    bool json = false;
    bool write_index = false;
    std::vector<std::string> dirs;
  };
  auto a = std::make_shared<Args>();
  auto* plugins = app.add_subcommand("plugins", "List plugins, node types, ports and parameters");
  plugins->add_flag("--json", a->json, "Machine-readable output");
  plugins->add_option("--path", a->dirs, "Extra folder to search first (repeatable)");
  plugins->add_flag("--write-index", a->write_index,
                    "Write index.json (what each plugin offers, so that listing commands, sinks "
                    "and node types loads no plugin) in every folder of the search path that "
                    "holds plugins; the build and `cmake --install` do it");
  return {plugins,
          [a] { return a->write_index ? write_indexes(a->dirs) : cmd_plugins(a->json, a->dirs); }};
}

}  // namespace amflow::cli
