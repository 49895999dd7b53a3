# expect-error: invalid-edge-syntax.yaml:9:5 edges\[0\]: expected 'node.output -> node.input', got 'src.out => dst.in'
amflow: 1
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10 }
edges:
  - src.out => dst.in
