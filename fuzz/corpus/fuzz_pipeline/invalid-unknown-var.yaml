# expect-error: invalid-unknown-var.yaml:7:31 nodes.src.rate: unknown variable '\$\{ctrl_rat\}'; did you mean 'ctrl_rate'\?; defined: ctrl_rate
amflow: 2
plugins: [testkit]
vars: { ctrl_rate: 100 }
clock: { duration: 1.0 }
nodes:
  src: { type: counter, rate: ${ctrl_rat} }
