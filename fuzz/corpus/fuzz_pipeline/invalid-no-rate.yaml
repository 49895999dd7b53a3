# expect-error: invalid-no-rate.yaml:6:3 node 'src' needs a 'rate' \(Hz\) or a 'trigger' \(one of its inputs\)
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter }
