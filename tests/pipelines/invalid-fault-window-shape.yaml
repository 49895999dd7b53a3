# expect-error: invalid-fault-window-shape.yaml:12:13 faults.x.window: expected \[start, end\] in seconds of sim time
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    input: dst.in
    kind: drop
    window: [1]
