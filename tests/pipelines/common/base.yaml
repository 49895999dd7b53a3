# Included by valid-include-vars.yaml: the including file wins.
amflow: 2
plugins: [testkit, basic]
vars: { shape: step }
clock: { mode: sim, duration: 0.5, seed: 3 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 100, inputs: { in: src.out } }
