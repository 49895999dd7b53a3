# expect-error: invalid-unknown-input-port.yaml:9:5 node 'dst' \(sink\) has no input 'inn'; did you mean 'in'\?
amflow: 1
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10 }
edges:
  - src.out -> dst.inn
