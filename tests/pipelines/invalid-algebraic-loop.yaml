# expect-error: invalid-algebraic-loop.yaml:11:5 algebraic loop: .*\n    a.out -> b.in .*\n    b.out -> a.in
amflow: 1
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  a: { type: relay, rate: 10 }
  b: { type: relay, rate: 10 }
  dst: { type: sink, rate: 10 }
edges:
  - a.out -> b.in
  - b.out -> a.in
  - b.out -> dst.in
