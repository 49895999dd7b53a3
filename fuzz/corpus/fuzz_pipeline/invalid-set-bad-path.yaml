# set: nodes.sorce.params.start=3
# expect-error: --set nodes.sorce.params.start=3 nodes.sorce.params.start: no key 'sorce' under 'nodes'; did you mean 'source'\?; existing keys: source, dst
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  source: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: source.out } }
