# expect-error: invalid-trigger-unknown.yaml:7:31 nodes.dst.trigger: trigger 'input' is not an input of 'sink'; did you mean 'in'\?; inputs: in
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, trigger: input, inputs: { in: src.out } }
