# expect-error: invalid-input-removed-by-variant.yaml:8:46 nodes.dst.inputs.in: input 'dst.in' takes 'src.out', but variant 'no_source' \(.*invalid-input-removed-by-variant.yaml:10:3\) removed node 'src'
# variant: no_source
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
variants:
  no_source: { nodes.src: null }
