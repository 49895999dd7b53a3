# expect-error: invalid-edges-list.yaml:8:3 edges: 'edges:' was the wiring of schema version 1; in version 2 each node names where its inputs come from
amflow: 2
plugins: [testkit]
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10 }
edges:
  - src.out -> dst.in
