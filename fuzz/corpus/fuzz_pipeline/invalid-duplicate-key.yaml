# expect-error: invalid-duplicate-key.yaml:7:3 src: duplicate key 'src' in the same mapping
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: 10 }
  src: { type: counter, rate: 20 }
