# expect-error: invalid-type-change-leftover.yaml:11:40 nodes.dst.params.bogus: unknown parameter 'bogus' for node type 'state_sink'
# variant: other
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
variants:
  # A type change drops what the old type had, not what the variant sets.
  other: { nodes.dst.type: state_sink, nodes.dst.params.bogus: 1 }
