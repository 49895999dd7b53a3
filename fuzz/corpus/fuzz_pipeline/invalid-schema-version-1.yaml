# expect-error: invalid-schema-version-1.yaml:2:9 amflow: schema version 1 \(a global 'edges:' list\) is not read any more: write 'amflow: 2' and give each node its inputs
amflow: 1
plugins: [testkit]
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10 }
edges:
  - src.out -> dst.in
