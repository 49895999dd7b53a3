# expect-error: invalid-fault-unknown-key.yaml:12:5 faults.x.windw: unknown key 'windw'; did you mean 'window'\?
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
    windw: [1, 2]
