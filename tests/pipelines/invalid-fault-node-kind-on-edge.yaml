# expect-error: invalid-fault-node-kind-on-edge.yaml:11:11 faults.x.kind: kind 'throw' acts on a node's steps, but the target is input 'dst.in'; kinds for an input or output: drop, delay
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    input: dst.in
    kind: throw
    window: [1, 2]
