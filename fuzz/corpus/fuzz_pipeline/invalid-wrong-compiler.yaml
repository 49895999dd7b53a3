# expect-error: invalid-wrong-compiler.yaml:3:11 was built with clang 3 / libc\+\+ 1000, but this amflow was built with
amflow: 2
plugins: [broken_wrong_compiler]
nodes:
  n: { type: other_node, rate: 1 }
