#!/usr/bin/python3
"""The framework's layering, checked from its sources (ctest: framework_layers).

framework/<layer>/ holds one layer: include/amflow/framework/*.hpp (its
public headers), src/ (its sources and private headers) and CMakeLists.txt
(its target, amflow_<layer>). A layer may use only the layers below it:

    load < resolve < engine < record < session < compare < cli

This script fails (exit 1, one line per violation: file, line, what it
includes, and the rule) when
  - a file includes a public header of a higher layer,
  - a file includes another layer's private header (a relative path into
    another folder),
  - a layer's CMakeLists.txt links a higher layer's target,
  - any file under framework/ includes a header of a plugin
    (plugins/*/include/amflow/<name>/...) or names a plugins/ folder in an
    include path: the framework depends on no plugin,
  - a public header is defined by two layers, or a header is included that
    no layer defines.
Usage: check_layers.py [REPO_ROOT] | --self-test
(--self-test builds a small tree with one violation of each kind and fails
unless every one is reported.)
"""
import os
import re
import sys

LAYERS = ["load", "resolve", "engine", "record", "session", "compare", "cli"]
# Processes that belong to a layer without being its library.
EXTRA_FOLDERS = {"video": "record"}
INCLUDE = re.compile(r'^\s*#\s*include\s*[<"]([^">]+)[">]')
LINK = re.compile(r"\bamflow_(load|resolve|engine|record|session|compare)\b")


def rank(layer):
    return LAYERS.index(layer)


def files_under(folder, exts):
    for root, _, names in os.walk(folder):
        for n in sorted(names):
            if n.endswith(exts):
                yield os.path.join(root, n)


def self_test():
    import io
    import tempfile
    from contextlib import redirect_stdout
    with tempfile.TemporaryDirectory() as root:
        def put(path, text):
            full = os.path.join(root, path)
            os.makedirs(os.path.dirname(full), exist_ok=True)
            with open(full, "w", encoding="utf-8") as f:
                f.write(text)
        put("framework/CMakeLists.txt", "add_subdirectory(load)\n")
        put("framework/load/include/amflow/framework/a.hpp",
            '#include "amflow/framework/e.hpp"\n')
        put("framework/load/src/a.cpp", '#include "amflow/ros_bridge/wire.hpp"\n'
            '#include "../../engine/src/engine_internal.hpp"\n')
        put("framework/load/CMakeLists.txt", "target_link_libraries(amflow_load amflow_engine)\n")
        put("framework/engine/include/amflow/framework/e.hpp", "\n")
        put("framework/engine/src/engine_internal.hpp", "\n")
        put("plugins/ros_bridge/include/amflow/ros_bridge/wire.hpp", "\n")
        out = io.StringIO()
        with redirect_stdout(out):
            rc = check(root)
        text = out.getvalue()
    expected = ["framework/load/include/amflow/framework/a.hpp:1: includes amflow/framework/e.hpp: "
                "a header of layer 'engine', above 'load'",
                "framework/load/src/a.cpp:1: includes amflow/ros_bridge/wire.hpp: the framework "
                "includes no plugin's header",
                "framework/load/src/a.cpp:2: includes ../../engine/src/engine_internal.hpp: a "
                "private header of layer 'engine'",
                "framework/load/CMakeLists.txt:1: layer 'load' links amflow_engine, a higher layer",
                "4 layering problem(s)"]
    missing = [e for e in expected if e not in text]
    for m in missing:
        print(f"self-test: not reported: {m}")
    if rc != 1 or missing:
        print(f"self-test failed (exit {rc}); the check printed:\n{text}")
        return 1
    print(f"self-test passed: all {len(expected) - 1} planted violations reported")
    return 0


def main():
    if sys.argv[1:] == ["--self-test"]:
        return self_test()
    return check(os.path.abspath(sys.argv[1] if len(sys.argv) > 1 else
                                 os.path.join(os.path.dirname(__file__), "..")))


def check(root):
    fw = os.path.join(root, "framework")
    problems = []

    # Which layer defines each public header.
    owner = {}
    for layer in LAYERS:
        inc = os.path.join(fw, layer, "include", "amflow", "framework")
        for f in files_under(inc, (".hpp",)):
            name = os.path.relpath(f, os.path.join(fw, layer, "include"))
            if name in owner:
                problems.append(f"{name}: defined by layers {owner[name]} and {layer}")
            owner[name] = layer
    if not owner:
        problems.append(f"{fw}: no layer folder with public headers found")

    # The plugins' public include prefixes (amflow/ros_bridge/, ...).
    plugin_prefixes = set()
    plugins = os.path.join(root, "plugins")
    for p in sorted(os.listdir(plugins)) if os.path.isdir(plugins) else []:
        inc = os.path.join(plugins, p, "include", "amflow")
        if os.path.isdir(inc):
            for d in os.listdir(inc):
                if os.path.isdir(os.path.join(inc, d)):
                    plugin_prefixes.add(f"amflow/{d}/")

    stray = [d for d in sorted(os.listdir(fw))
             if os.path.isdir(os.path.join(fw, d)) and d not in LAYERS and d not in EXTRA_FOLDERS]
    for d in stray:
        problems.append(f"framework/{d}/: a folder that is no layer ({', '.join(LAYERS)})")

    for folder in LAYERS + list(EXTRA_FOLDERS):
        layer = EXTRA_FOLDERS.get(folder, folder)
        base = os.path.join(fw, folder)
        for f in files_under(base, (".cpp", ".hpp", ".h", ".in")):
            rel = os.path.relpath(f, root)
            with open(f, encoding="utf-8") as fh:
                for lineno, line in enumerate(fh, 1):
                    m = INCLUDE.match(line)
                    if not m:
                        continue
                    inc = m.group(1)
                    where = f"{rel}:{lineno}: includes {inc}"
                    if "plugins/" in inc or any(inc.startswith(p) for p in plugin_prefixes):
                        problems.append(f"{where}: the framework includes no plugin's header")
                        continue
                    if inc.startswith("amflow/framework/"):
                        o = owner.get(inc)
                        if o is None:
                            problems.append(f"{where}: no layer defines it")
                        elif rank(o) > rank(layer):
                            problems.append(
                                f"{where}: a header of layer '{o}', above '{layer}' "
                                f"(order: {' < '.join(LAYERS)})")
                        continue
                    if not inc.startswith("amflow/") and "/" in inc and inc.startswith(".."):
                        target = os.path.normpath(os.path.join(os.path.dirname(f), inc))
                        t_folder = os.path.relpath(target, fw).split(os.sep)[0]
                        t_layer = EXTRA_FOLDERS.get(t_folder, t_folder)
                        if t_layer != layer:
                            problems.append(
                                f"{where}: a private header of layer '{t_layer}' (use its "
                                f"public headers)")
        cm = os.path.join(base, "CMakeLists.txt")
        if os.path.exists(cm):
            with open(cm, encoding="utf-8") as fh:
                for lineno, line in enumerate(fh, 1):
                    code = line.split("#", 1)[0]
                    if "plugins/" in code:
                        problems.append(f"{os.path.relpath(cm, root)}:{lineno}: names a plugins/ "
                                        "folder: the framework depends on no plugin")
                    for t in LINK.findall(code):
                        if rank(t) > rank(layer):
                            problems.append(
                                f"{os.path.relpath(cm, root)}:{lineno}: layer '{layer}' links "
                                f"amflow_{t}, a higher layer")
    top = os.path.join(fw, "CMakeLists.txt")
    with open(top, encoding="utf-8") as fh:
        for lineno, line in enumerate(fh, 1):
            if "plugins/" in line.split("#", 1)[0]:
                problems.append(f"framework/CMakeLists.txt:{lineno}: names a plugins/ folder")

    for p in problems:
        print(p)
    n = sum(1 for layer in LAYERS for _ in files_under(os.path.join(fw, layer), (".cpp", ".hpp")))
    print(f"{len(problems)} layering problem(s) in {n} files of {len(LAYERS)} layers")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())
