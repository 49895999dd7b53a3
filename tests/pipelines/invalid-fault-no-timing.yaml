# expect-error: invalid-fault-no-timing.yaml:9:3 faults.x: fault 'x' needs a 'window: \[start, end\]'
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x: { input: dst.in, kind: drop }
