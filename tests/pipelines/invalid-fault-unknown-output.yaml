# expect-error: invalid-fault-unknown-output.yaml:10:13 faults.x.output: fault 'x': node 'src' \(counter\) has no output 'outt'; did you mean 'out'\?; outputs: out \(amflow.msgs.Scalar\)
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    output: src.outt
    kind: drop
    window: [1, 2]
