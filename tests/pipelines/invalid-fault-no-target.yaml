# expect-error: invalid-fault-no-target.yaml:9:3 faults.x: fault 'x' needs a target: one of 'input: node.input'
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x: { kind: drop, window: [1, 2] }
