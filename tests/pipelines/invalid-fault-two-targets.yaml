# expect-error: invalid-fault-two-targets.yaml:11:5 faults.x.output: fault 'x' has both 'input' and 'output': give exactly one of input, output, node
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    input: dst.in
    output: src.out
    kind: drop
    window: [1, 2]
