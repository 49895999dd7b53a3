# expect-error: invalid-variant-path.yaml:10:10 variants.*no key 'ctrl' under 'nodes'; did you mean 'src'\?|nodes.ctrl.rate: no key 'ctrl' under 'nodes'
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
variants:
  ok: { nodes.src.rate: 20 }
  bad: { nodes.ctrl.rate: 20 }
