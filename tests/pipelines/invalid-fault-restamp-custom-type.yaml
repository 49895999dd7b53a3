# expect-error: invalid-fault-restamp-custom-type.yaml:9:53 faults.x.restamp: fault 'x': input 'dst.in' carries testkit.Blob: restamp needs
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: blob_source, rate: 10 }
  dst: { type: blob_sink, rate: 10, inputs: { in: src.out } }
faults:
  x: { input: dst.in, kind: freeze, window: [1, 2], restamp: true }
