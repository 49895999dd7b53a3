# expect-error: invalid-fault-kind-for-type.yaml:11:11 faults.x.kind: fault 'x': input 'dst.in' carries amflow.msgs.Scalar: kind 'degrade' works on amflow.msgs.PointCloud only
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10, inputs: { in: src.out } }
faults:
  x:
    input: dst.in
    kind: degrade
    keep: 0.5
    window: [1, 2]
