# expect-error: invalid-unknown-output-port.yaml:9:5 edges: edge 'src.output -> dst.in': node 'src' \(counter\) has no output 'output'; did you mean 'out'\?; outputs: out \(amflow.msgs.Scalar\)
amflow: 1
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10 }
edges:
  - src.output -> dst.in
