# expect-error: invalid-input-twice.yaml:8:53 duplicate key 'in'
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  a: { type: counter, rate: 10 }
  b: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: a.out, in: b.out } }
