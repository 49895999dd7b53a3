# expect-error: invalid-node-key.yaml:6:25 nodes.src.rat: unknown key 'rat'; did you mean 'rate'\?; valid keys: type, rate, trigger, inputs, params, on_fault, latency
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rat: 10 }
