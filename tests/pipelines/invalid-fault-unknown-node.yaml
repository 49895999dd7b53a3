# expect-error: invalid-fault-unknown-node.yaml:10:12 faults.x.input: fault 'x': no node named 'dts'; did you mean 'dst'\?; nodes: src, dst
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    input: dts.in
    kind: drop
    window: [1, 2]
