# expect-error: invalid-unknown-edge-node.yaml:9:5 edge 'src.out -> dts.in': no node named 'dts'; did you mean 'dst'\?
amflow: 1
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10 }
edges:
  - src.out -> dts.in
