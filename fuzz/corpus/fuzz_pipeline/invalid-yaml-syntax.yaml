# expect-error: invalid-yaml-syntax.yaml:6:6 invalid YAML: end of map flow not found
amflow: 2
plugins: [testkit]
nodes:
  src: { type: counter, rate: 10
  dst: { type: sink, rate: 10 }
