# expect-error: invalid-fault-enabled.yaml:9:60 faults.x.enabled: expected true or false
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x: { input: dst.in, kind: drop, window: [1, 2], enabled: yes-please }
