# expect-error: invalid-wrong-abi.yaml:3:11 plugin '.*amflow_broken_wrong_abi.so' was built against amflow SDK ABI version 999, but this amflow uses ABI version 4: rebuild the plugin
amflow: 2
plugins: [broken_wrong_abi]
nodes:
  n: { type: future_node, rate: 1 }
