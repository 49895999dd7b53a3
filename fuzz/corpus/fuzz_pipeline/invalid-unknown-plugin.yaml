# expect-error: invalid-unknown-plugin.yaml:3:18 plugins: plugin 'testkti' not found; did you mean 'testkit'\?\n  searched: .*amflow_testkti.so
amflow: 2
plugins: [basic, testkti]
nodes:
  src: { type: counter, rate: 10 }
