# expect-error: invalid-node-key-inputs.yaml:7:32 nodes.dst.input: unknown key 'input'; did you mean 'inputs'\?
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, input: { in: src.out } }
