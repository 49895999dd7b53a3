# expect-error: invalid-rate-not-number.yaml:6:31 nodes.src.rate: expected a number, got 'fast'
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: fast }
