# expect-error: invalid-fault-edge-kind-on-node.yaml:11:11 faults.x.kind: kind 'drop' acts on messages, but the target is node 'src'; kinds for a node: throw, overrun
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    node: src
    kind: drop
    window: [1, 2]
