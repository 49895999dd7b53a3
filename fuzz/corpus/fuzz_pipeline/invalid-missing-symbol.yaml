# expect-error: invalid-missing-symbol.yaml:3:11 cannot load plugin '.*amflow_broken_missing_symbol.so': .*undefined symbol: amflow_symbol_that_no_library_defines
amflow: 2
plugins: [broken_missing_symbol]
nodes:
  n: { type: uses_missing, rate: 1 }
