# expect-error: invalid-missing-version.yaml:2:1 amflow: missing 'amflow: 2'
plugins: [testkit]
nodes:
  src: { type: counter, rate: 10 }
