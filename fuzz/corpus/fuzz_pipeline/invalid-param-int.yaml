# expect-error: invalid-param-int.yaml:6:52 nodes.src.params.start: expected an integer, got '2.5'
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10, params: { start: 2.5 } }
