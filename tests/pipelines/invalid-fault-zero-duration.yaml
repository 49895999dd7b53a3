# expect-error: invalid-fault-zero-duration.yaml:12:15 faults.x.duration: duration \(s\) must be a positive number, got 0
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    node: src
    kind: overrun
    duration: 0
    rate: 0.1
