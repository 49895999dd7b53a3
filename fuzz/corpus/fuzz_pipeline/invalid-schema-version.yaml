# expect-error: invalid-schema-version.yaml:2:9 amflow: unsupported schema version 3; this amflow reads version 2
amflow: 3
plugins: [testkit]
nodes:
  src: { type: counter, rate: 10 }
