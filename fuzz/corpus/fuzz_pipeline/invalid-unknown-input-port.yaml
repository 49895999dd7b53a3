# expect-error: invalid-unknown-input-port.yaml:7:42 nodes.dst.inputs.inn: node .dst. \(sink\) has no input .inn.; did you mean .in.\?
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { inn: src.out } }
