# expect-error: invalid-unknown-node-type.yaml:6:16 nodes.src.type: unknown node type 'countr'; did you mean 'counter'\?; known: .*counter.*sink
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: countr, rate: 10 }
