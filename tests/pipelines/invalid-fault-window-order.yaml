# expect-error: invalid-fault-window-order.yaml:12:13 faults.x.window: the window is empty: start must be before end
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
    window: [3, 2]
