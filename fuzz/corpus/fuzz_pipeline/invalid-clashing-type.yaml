# expect-error: invalid-clashing-type.yaml:3:20 declares node type 'counter', already provided by plugin 'testkit'
amflow: 2
plugins: [testkit, clashing_type]
nodes:
  n: { type: counter, rate: 1 }
