# expect-error: invalid-configure-error.yaml:6:43 nodes.n.params.fail: configure failed: this node was told to fail \(fail: true\)
amflow: 2
plugins: [testkit]
clock: { duration: 1.0 }
nodes:
  n: { type: config_fail, params: { fail: true } }
