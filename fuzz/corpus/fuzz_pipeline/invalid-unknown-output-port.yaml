# expect-error: invalid-unknown-output-port.yaml:7:46 nodes.dst.inputs.in: input 'dst.in' takes 'src.output', but node 'src' \(counter\) has no output 'output'; did you mean 'out'\?; outputs: out \(amflow.msgs.Scalar\)
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.output } }
