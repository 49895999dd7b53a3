# expect-error: invalid-latency.yaml:6:44 nodes.src.latency: latency must be a non-negative number of seconds
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10, latency: -0.1 }
