# expect-error: invalid-no-manifest.yaml:3:11 amflow_broken_no_manifest.so' is not an amflow plugin: it does not export the symbol 'amflow_plugin_manifest'
amflow: 2
plugins: [broken_no_manifest]
nodes:
  n: { type: whatever, rate: 1 }
