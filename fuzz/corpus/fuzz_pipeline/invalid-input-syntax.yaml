# expect-error: invalid-input-syntax.yaml:7:46 nodes.dst.inputs.in: expected 'node.output' \(the producer of input 'in'\), got 'src.out -> dst.in'
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: "src.out -> dst.in" } }
