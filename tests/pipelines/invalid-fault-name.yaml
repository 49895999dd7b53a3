# expect-error: invalid-fault-name.yaml:9:3 faults.lidar-dropout: fault names are identifiers
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  lidar-dropout: { input: dst.in, kind: drop, window: [1, 2] }
