# expect-error: invalid-duplicate-type.yaml:3:11 amflow_broken_duplicate_type.so' declares node type 'dup' twice
amflow: 2
plugins: [broken_duplicate_type]
nodes:
  n: { type: dup, rate: 1 }
