# expect-error: invalid-rate-negative.yaml:6:31 nodes.src.rate: rate must be in \(0, 1e6\] Hz, got -5
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: -5 }
