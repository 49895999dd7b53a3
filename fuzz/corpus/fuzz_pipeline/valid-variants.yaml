# Variants are named sets of overrides, checked even when not applied.
amflow: 2
name: variants
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
variants:
  fast: { nodes.src.rate: 100, nodes.dst.rate: 100 }
  offset: { nodes.src.params.start: 1000 }
