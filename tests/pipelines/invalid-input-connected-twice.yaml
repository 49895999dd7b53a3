# expect-error: invalid-input-connected-twice.yaml:11:5 input 'dst.in' is connected twice: by 'a.out -> dst.in' \(.*invalid-input-connected-twice.yaml:10:5\) and by 'b.out -> dst.in'
amflow: 1
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  a: { type: counter, rate: 10 }
  b: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10 }
edges:
  - a.out -> dst.in
  - b.out -> dst.in
