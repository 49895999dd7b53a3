# The smallest pipeline: a source and a sink.
amflow: 1
name: minimal
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  dst: { type: sink, rate: 10 }
edges:
  - src.out -> dst.in
