# expect-error: invalid-fault-unknown-port.yaml:10:12 faults.x.input: fault 'x': node 'dst' \(sink\) has no input 'inn'; did you mean 'in'\?; inputs: in \(amflow.msgs.Scalar\)
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    input: dst.inn
    kind: drop
    window: [1, 2]
