# expect-error: invalid-fault-output-unconsumed.yaml:9:16 faults.x.output: fault 'x': output 'src.out' has no consumers
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: optional_sink, rate: 10 }
faults:
  x: { output: src.out, kind: drop, window: [1, 2] }
