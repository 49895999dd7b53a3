# expect-error: invalid-fault-negative-param.yaml:12:12 faults.x.sigma: sigma must be a positive number, got -1
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    input: dst.in
    kind: noise
    sigma: -1
    window: [1, 2]
