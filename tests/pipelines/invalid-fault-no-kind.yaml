# expect-error: invalid-fault-no-kind.yaml:9:3 faults.x.kind: fault 'x' needs a 'kind'
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x: { input: dst.in, window: [1, 2] }
