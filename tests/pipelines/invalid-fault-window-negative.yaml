# expect-error: invalid-fault-window-negative.yaml:12:13 faults.x.window: the window starts before the run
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
    window: [-1, 2]
