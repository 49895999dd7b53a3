# expect-error: invalid-missing-version.yaml:2:1 amflow: missing 'amflow: 1'
plugins: [testkit]
nodes:
  src: { type: counter, rate: 10 }
