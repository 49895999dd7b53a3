# expect-error: invalid-fault-missing-param.yaml:11:11 faults.x.delay: kind 'delay' needs 'delay'
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    input: dst.in
    kind: delay
    window: [1, 2]
