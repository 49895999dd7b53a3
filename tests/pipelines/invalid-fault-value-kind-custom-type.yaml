# expect-error: invalid-fault-value-kind-custom-type.yaml:9:29 faults.x.kind: fault 'x': input 'dst.in' carries testkit.Blob: kind 'noise' changes values, which works on the standard messages \(amflow.msgs.\*\) only, not on testkit.Blob; the kinds that work on any type: drop, delay, freeze
amflow: 2
plugins: [testkit]
clock: { duration: 5.0 }
nodes:
  src: { type: blob_source, rate: 10 }
  dst: { type: blob_sink, rate: 10, inputs: { in: src.out } }
faults:
  x: { input: dst.in, kind: noise, sigma: 1, window: [1, 2] }
