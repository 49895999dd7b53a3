# variant: late
# expect-error: invalid-fault-variant.yaml:13:22 faults.x.window: a window outside the run: it ends at 9 s but clock.duration is 5.0 s
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x: { input: dst.in, kind: drop, window: [1, 2], enabled: false }
variants:
  late:
    faults.x.window: [4, 9]
    faults.x.enabled: true
