# set: nodes.src.params.strat=3
# expect-error: --set nodes.src.params.strat=3 nodes.src.params.strat: unknown parameter 'strat' for node type 'counter'; did you mean 'start'\?; valid: start
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
