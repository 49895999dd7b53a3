# set: faults.lidar_dropot.enabled=true
# expect-error: --set faults.lidar_dropot.enabled=true no key 'lidar_dropot' under 'faults'; did you mean 'lidar_dropout'\?
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  lidar_dropout: { input: dst.in, kind: drop, window: [1, 2], enabled: false }
