#!/usr/bin/python3
"""Every function under framework/ at most 80 lines (ctest: framework_function_length).

A function's length is counted from the first line of its signature to its
closing brace, both included. The scan matches braces after removing
comments, string and character literals (raw strings included) and
preprocessor lines; at namespace or class scope, a brace whose statement has
balanced parentheses, a '(' and no top-level '=' opens a function body
(free functions, methods defined in a class, constructors with their
initializer lists, operators). Braces inside a body (lambdas, blocks) count
toward the function that holds them; a lambda or initializer at namespace
scope is data, not a function.

This script fails (exit 1, one line per function: file, line, name, length)
when a function in framework/**/*.cpp is longer than the limit.
Usage: check_function_length.py [REPO_ROOT] [--limit N] [--list] | --self-test
(--list prints every function over the limit and exits 0; --self-test
scans planted cases and fails unless exactly the long ones are reported.)
"""
import os
import re
import sys

LIMIT = 80
SCOPE = re.compile(r"^(?:template\s*<.*>\s*)?(?:namespace|class|struct|union|enum|extern\s+\"C\")\b")
OPERATOR = re.compile(r"\boperator\b")
ACCESS = re.compile(r"^\s*(?:public|private|protected)\s*$")


def strip_code(text):
    """The text with comments, literals and preprocessor lines blanked out
    (newlines kept, so that line numbers stay)."""
    out = []
    i, n = 0, len(text)
    line_start = True
    while i < n:
        c = text[i]
        if line_start and c in " \t":
            out.append(c)
            i += 1
            continue
        if line_start and c == "#":  # a preprocessor line, with its continuations
            while i < n and text[i] != "\n":
                if text[i] == "\\" and i + 1 < n and text[i + 1] == "\n":
                    out.append(" \n")
                    i += 2
                    continue
                out.append(" ")
                i += 1
            continue
        line_start = False
        if c == "\n":
            out.append(c)
            line_start = True
            i += 1
        elif text.startswith("//", i):
            while i < n and text[i] != "\n":
                out.append(" ")
                i += 1
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r"[^\n]", " ", text[i:j]))
            i = j
        elif c == "R" and i + 1 < n and text[i + 1] == '"' and (i == 0 or not (
                text[i - 1].isalnum() or text[i - 1] == "_")):
            m = re.match(r'R"([^(\s]*)\(', text[i:])
            if not m:
                out.append(c)
                i += 1
                continue
            end = text.find(")" + m.group(1) + '"', i + m.end())
            end = n if end < 0 else end + len(m.group(1)) + 2
            out.append('""' + re.sub(r"[^\n]", " ", text[i + 2:end]))
            i = end
        elif c in "\"'":
            if c == "'" and i > 0 and text[i - 1].isalnum():  # a digit separator: 1'000
                out.append(" ")
                i += 1
                continue
            j = i + 1
            while j < n and text[j] != c and text[j] != "\n":
                j += 2 if text[j] == "\\" else 1
            out.append(c + " " * (min(j, n) - i - 1) + c)
            i = j + 1
        else:
            out.append(c)
            i += 1
    return "".join(out)


def balanced(head):
    depth = 0
    for ch in head:
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
    return depth == 0


def top_level_equals(head):
    """Whether `head` has an '=' outside parentheses and angle-free
    comparisons: a variable's initializer (or a defaulted function, no body)."""
    depth = 0
    for k, ch in enumerate(head):
        if ch == "(":
            depth += 1
        elif ch == ")":
            depth -= 1
        elif ch == "=" and depth == 0:
            prev = head[k - 1] if k else ""
            nxt = head[k + 1] if k + 1 < len(head) else ""
            if prev in "=!<>" or nxt == "=":
                continue
            return True
    return False


def function_name(head):
    m = re.search(r"((?:[~\w]+::)*operator\s*[^\s(]+|[~\w:]+)\s*\(", head)
    return m.group(1) if m else head.strip()[:40]


def functions(text):
    """(first line, last line, name) of every function body in `text`."""
    code = strip_code(text)
    found = []
    # A stack of scopes: "scope" (namespace, class), "func" (a body being
    # measured), "other" (a brace skipped: data, enum, init list).
    stack = []
    head_start = None  # offset of the statement's first character
    i, n = 0, len(code)
    line_of = [0] * (n + 1)
    line = 1
    for k in range(n):
        line_of[k] = line
        if code[k] == "\n":
            line += 1
    line_of[n] = line

    def head_text(end):
        return code[head_start:end] if head_start is not None else ""

    def in_body():
        return any(kind != "scope" for kind, _, _ in stack)

    pending_func = None  # a function whose body started: (first line, name)
    while i < n:
        c = code[i]
        if c in " \t\n":
            i += 1
            continue
        if in_body():
            if c == "{":
                stack.append(("other", i, None))
            elif c == "}":
                kind, _, info = stack.pop()
                if kind == "func":
                    found.append((info[0], line_of[i], info[1]))
                    head_start = None
            i += 1
            continue
        if c == "{":
            head = head_text(i)
            flat = " ".join(head.split())
            if SCOPE.match(flat) or not flat:
                stack.append(("scope" if not flat.startswith("enum") else "other", i, None))
                head_start = None
            elif balanced(flat) and "(" in flat and (OPERATOR.search(flat) or
                                                      not top_level_equals(flat)):
                ctor_init = re.search(r"\)\s*(?:noexcept\s*)?:[^:]", flat)
                if ctor_init and re.search(r"[\w>]\s*$", flat) and not re.search(
                        r"\b(?:const|override|final|noexcept|mutable|try)\s*$", flat):
                    # A member's brace initializer in a constructor's list.
                    depth = 1
                    i += 1
                    while i < n and depth:
                        depth += {"{": 1, "}": -1}.get(code[i], 0)
                        i += 1
                    continue
                stack.append(("func", i, (line_of[head_start], function_name(flat))))
            else:
                stack.append(("other", i, None))
            i += 1
            continue
        if c == "}":
            if stack:
                stack.pop()
            head_start = None
            i += 1
            continue
        if c == ";":
            head_start = None
            i += 1
            continue
        if c == ":" and ACCESS.match(head_text(i)) and code[i + 1:i + 2] != ":":
            head_start = None  # public: / private: / protected:
            i += 1
            continue
        if head_start is None:
            head_start = i
        i += 1
    return found


def check(root, limit, list_only=False):
    bad = []
    base = os.path.join(root, "framework")
    for folder, _, names in os.walk(base):
        for name in sorted(names):
            if not name.endswith(".cpp"):
                continue
            path = os.path.join(folder, name)
            with open(path, encoding="utf-8") as f:
                text = f.read()
            for first, last, fname in functions(text):
                length = last - first + 1
                if length > limit:
                    bad.append((os.path.relpath(path, root), first, fname, length))
    for path, first, fname, length in sorted(bad):
        print(f"{path}:{first}: {fname}() is {length} lines long (at most {limit}): "
              "split it into functions that each do one thing")
    if list_only:
        return 0
    return 1 if bad else 0


def self_test():
    body = lambda k: "".join(f"  x += {j};\n" for j in range(k))
    text = (
        "// a comment { with braces }\n"
        "#define M(x) { x }\n"
        "namespace a {\n"
        "namespace {\n"
        "const char* s = \"}{\";\n"
        "const std::vector<int> v = {1, 2,\n3};\n"
        "int short_one(int x) {\n" + body(10) + "  return x;\n}\n"
        "int long_free(int x) {\n" + body(85) + "  if (x) { return [] { return 1; }(); }\n"
        "  return x;\n}\n"
        "}  // namespace\n"
        "class C {\n public:\n"
        "  C(int a) : a_{a}, b_(a) {\n" + body(90) + "  }\n"
        "  int ok() const { return a_; }\n"
        "  static constexpr int k = 3;\n"
        "  int a_, b_;\n};\n"
        "auto raw = R\"x(not { a brace)x\";\n"
        "template <class T>\nT long_template(T t)\n{\n" + body(81) + "  return t;\n}\n"
        "bool operator==(const C& l, const C& r) {\n" + body(3) + "  return true;\n}\n"
        "enum class E { kA, kB };\n"
        "int exactly_80() {\n" + body(78) + "}\n"
        "}  // namespace a\n")
    got = {(name, last - first + 1) for first, last, name in functions(text)}
    want = {("short_one", 13), ("long_free", 89), ("C", 92), ("ok", 1), ("long_template", 86),
            ("operator==", 6), ("exactly_80", 80)}
    if got != want:
        print("self-test failed:\n  got  " + str(sorted(got)) + "\n  want " + str(sorted(want)))
        return 1
    print("self-test passed: " + str(len(want)) + " functions measured")
    return 0


def main():
    args = sys.argv[1:]
    if args == ["--self-test"]:
        return self_test()
    limit, list_only, root = LIMIT, False, None
    while args:
        a = args.pop(0)
        if a == "--limit":
            limit = int(args.pop(0))
        elif a == "--list":
            list_only = True
        else:
            root = a
    root = os.path.abspath(root or os.path.join(os.path.dirname(__file__), ".."))
    return check(root, limit, list_only)


if __name__ == "__main__":
    sys.exit(main())
