# expect-error: invalid-schema-version.yaml:2:9 amflow: unsupported schema version 2; this amflow reads version 1
amflow: 2
plugins: [testkit]
nodes:
  src: { type: counter, rate: 10 }
