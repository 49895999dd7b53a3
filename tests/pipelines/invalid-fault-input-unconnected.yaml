# expect-error: invalid-fault-input-unconnected.yaml:9:15 faults.x.input: fault 'x': input 'dst.in' is not connected: nothing to fault
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: optional_sink, rate: 10 }
faults:
  x: { input: dst.in, kind: drop, window: [1, 2] }
