# expect-error: invalid-algebraic-loop.yaml:8:45 nodes.b.inputs.in: algebraic loop: .*\n    a.out -> b.in .*\n    b.out -> a.in
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  a: { type: relay, rate: 10, inputs: { in: b.out } }
  b: { type: relay, rate: 10, inputs: { in: a.out } }
  dst: { type: sink, rate: 10, inputs: { in: b.out } }
