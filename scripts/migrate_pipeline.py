#!/usr/bin/env python3
"""Rewrites amflow pipeline files from schema version 1 (one global `edges:`
list) to version 2 (each node names where its inputs come from), keeping
comments and layout:

    edges:                                  nodes:
      - sim.imu -> estimator.imu      =>      estimator:
                                                type: mocap_estimator
                                                inputs: { imu: sim.imu }

    scripts/migrate_pipeline.py FILE...          rewrite in place
    scripts/migrate_pipeline.py --check FILE...  only say what would change

Edges whose consumer node is not defined in the same file (it comes from an
included file), and `edges:` inside variants, are reported and left for a
person: with version 2 an include or a variant only names the inputs it
changes.
"""
import re
import sys

EDGE = re.compile(r"([A-Za-z_]\w*)\.([A-Za-z_]\w*)\s*->\s*([A-Za-z_]\w*)\.([A-Za-z_]\w*)")
TOP_KEY = re.compile(r"^([A-Za-z_]\w*)\s*:")


def split_edges_block(lines):
    """Returns (start, end, edges) of the top-level `edges:` block, or None."""
    for i, line in enumerate(lines):
        if re.match(r"^edges\s*:", line):
            j = i + 1
            while j < len(lines) and (not lines[j].strip() or lines[j][0] in " \t-#"
                                      or (lines[i].count("[") > lines[i].count("]")
                                          and "]" not in "".join(lines[i:j]))):
                j += 1
            # Drop trailing blank or comment lines that belong to what follows.
            while j > i + 1 and (not lines[j - 1].strip() or lines[j - 1].lstrip().startswith("#")):
                j -= 1
            text = "".join(l.split("#", 1)[0] for l in lines[i:j])
            return i, j, EDGE.findall(text)
    return None


def node_lines(lines):
    """Maps node name -> (line index, indent, is_flow) for the `nodes:` section."""
    out = {}
    in_nodes = False
    indent = None
    for i, line in enumerate(lines):
        if TOP_KEY.match(line):
            in_nodes = line.startswith("nodes")
            indent = None
            continue
        if not in_nodes or not line.strip() or line.lstrip().startswith("#"):
            continue
        ind = len(line) - len(line.lstrip())
        if indent is None:
            indent = ind
        if ind == indent:
            m = re.match(r"\s*([A-Za-z_]\w*)\s*:\s*(.*)$", line)
            if m:
                out[m.group(1)] = (i, ind, m.group(2).startswith("{"))
    return out


def migrate(text):
    lines = text.splitlines(keepends=True)
    notes = []
    block = split_edges_block(lines)
    if block is None:
        return text, notes
    start, end, edges = block
    by_node = {}
    for fn, fp, tn, tp in edges:
        by_node.setdefault(tn, []).append((tp, f"{fn}.{fp}"))
    nodes = node_lines(lines)
    inserts = {}  # line index -> replacement text
    for node, ins in by_node.items():
        if node not in nodes:
            notes.append(f"node '{node}' is not defined in this file: add its inputs by hand: "
                         + ", ".join(f"{p}: {s}" for p, s in ins))
            continue
        i, ind, flow = nodes[node]
        mapping = "{ " + ", ".join(f"{p}: {s}" for p, s in ins) + " }"
        if flow:
            line = lines[i].rstrip("\n")
            k = line.rfind("}")
            inserts[i] = line[:k].rstrip() + ", inputs: " + mapping + " " + line[k:] + "\n"
        else:
            # After the node's `type:` line (or its key line if it has none).
            j = i + 1
            child = " " * (ind + 2)
            while j < len(lines) and (lines[j].startswith(child) or not lines[j].strip()):
                if re.match(r"\s*type\s*:", lines[j]):
                    child = lines[j][: len(lines[j]) - len(lines[j].lstrip())]
                    break
                j += 1
            at = j if j < len(lines) and re.match(r"\s*type\s*:", lines[j]) else i
            entry = f"{child}inputs: {mapping}\n"
            if len(entry) > 100:
                entry = f"{child}inputs:\n" + "".join(f"{child}  {p}: {s}\n" for p, s in ins)
            inserts[at] = lines[at] + entry
    out = []
    for i, line in enumerate(lines):
        if start <= i < end:
            continue
        out.append(inserts.get(i, line))
    result = "".join(out)
    result = re.sub(r"^amflow\s*:\s*1\b", "amflow: 2", result, flags=re.M)
    if re.search(r"^\s+edges\s*:", result, flags=re.M):
        notes.append("a variant sets 'edges:': replace it by the inputs it changes")
    return result, notes


def main(argv):
    check = "--check" in argv
    files = [a for a in argv if a != "--check"]
    if not files:
        print(__doc__)
        return 2
    status = 0
    for f in files:
        with open(f) as fh:
            text = fh.read()
        new, notes = migrate(text)
        if re.search(r"^amflow\s*:\s*1\b", new, flags=re.M):
            new = re.sub(r"^amflow\s*:\s*1\b", "amflow: 2", new, flags=re.M)
        for n in notes:
            print(f"{f}: {n}")
            status = 1
        if new != text:
            print(f"{f}: {'would be ' if check else ''}migrated to schema version 2")
            if not check:
                with open(f, "w") as fh:
                    fh.write(new)
    return status


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
